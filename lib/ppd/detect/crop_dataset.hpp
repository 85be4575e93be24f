// Folders of training crops (shared/data/crops: vehicles/<source>/*.png,
// non-vehicles/<source>/*.png) split for training and testing. GTI crops
// come from video, so neighbours are near-duplicates: the split is by blocks
// of consecutive file numbers, never at random.
#pragma once

#include <string>
#include <vector>

namespace ppd::det {

struct CropSplit {
  std::vector<std::string> train, test;  // file paths
};

// The .png files of `folder` in file-number order; every `every`-th block of
// `block` consecutive files (the last of each cycle) is held out for testing.
CropSplit splitCropFolder(const std::string& folder, int block = 50, int every = 5);

// The sub-folders of `dir` (sorted), for example vehicles/GTI_Far.
std::vector<std::string> cropFolders(const std::string& dir);

}  // namespace ppd::det

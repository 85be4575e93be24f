#include "ppd/detect/crop_dataset.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace ppd::det {

namespace {

// The number in a crop's name (image0042.png, 42.png, extra42.png); -1 without one.
long long fileNumber(const std::string& name) {
  long long n = -1;
  for (char c : name) {
    if (std::isdigit(static_cast<unsigned char>(c)))
      n = (n < 0 ? 0 : n) * 10 + (c - '0');
    else if (n >= 0 && c == '.')
      break;
  }
  return n;
}

}  // namespace

CropSplit splitCropFolder(const std::string& folder, int block, int every) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(folder)) throw std::runtime_error("no crop folder " + folder);
  std::vector<std::pair<long long, std::string>> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().extension() == ".png") files.emplace_back(fileNumber(e.path().filename().string()), e.path().string());
  std::sort(files.begin(), files.end());
  CropSplit s;
  for (std::size_t i = 0; i < files.size(); i++)
    (int(i / std::size_t(block)) % every == every - 1 ? s.test : s.train).push_back(files[i].second);
  return s;
}

std::vector<std::string> cropFolders(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::runtime_error("no crop directory " + dir);
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace ppd::det

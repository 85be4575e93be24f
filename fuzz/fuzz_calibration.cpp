// lib/ppd/odometry/kitti.cpp: the calibration files a user hands to ppdodometry
// and the tools: readCalibration (a KITTI calib.txt or an OpenCV
// YAML/XML/JSON file) and readGroundCalibration (ppd-calibrate-ground's
// homography). Both read only paths, so the input goes to one scratch file.
// A bad file must be refused with std::runtime_error (cv::Exception is
// wrapped by the readers); an accepted camera has a focal length; an
// accepted ground calibration round-trips through writeGroundCalibration.
#include "fuzz_common.hpp"

#include "ppd/odometry/kitti.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace {

bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static ppd::fuzz::ScratchFile input("calib"), written("ground");
  const std::string& path = input.write(data, size);

  try {
    const ppd::Intrinsics k = ppd::odo::readCalibration(path);
    FUZZ_CHECK(k.fx > 0 && k.fy > 0, "accepted fx %g fy %g", k.fx, k.fy);
    FUZZ_CHECK(k.width >= 0 && k.height >= 0, "accepted a %dx%d image", k.width, k.height);
  } catch (const std::runtime_error&) {
  }

  ppd::odo::GroundCalibration g;
  try {
    g = ppd::odo::readGroundCalibration(path);
  } catch (const std::runtime_error&) {
    return 0;
  }
  FUZZ_CHECK(g.size.width > 0 && g.size.height > 0, "accepted a %dx%d image", g.size.width, g.size.height);
  // OpenCV's FileStorage picks the format from the name when writing.
  static const std::string yaml = written.path() + ".yaml";
  ppd::odo::writeGroundCalibration(yaml, g, 0.5, 4);
  const ppd::odo::GroundCalibration back = ppd::odo::readGroundCalibration(yaml);
  std::remove(yaml.c_str());
  FUZZ_CHECK(back.size == g.size, "size %dx%d read back as %dx%d", g.size.width, g.size.height, back.size.width,
             back.size.height);
  for (int i = 0; i < 9; i++)
    FUZZ_CHECK(same(back.image_to_ground.val[i], g.image_to_ground.val[i]), "element %d: %.17g read back as %.17g",
               i, g.image_to_ground.val[i], back.image_to_ground.val[i]);
  return 0;
}

#include "ppd/sim/ground_truth.hpp"

#include "ppd/json.hpp"
#include "ppd/vocabulary.hpp"

#include <cmath>
#include <stdexcept>

namespace ppd::sim {

namespace {

// World (x right, y up, z forward) to camera rotation for a camera at heading
// h pitched down by p; rows are the camera axes in world coordinates.
void worldToCamera(double h, double p, double r[9]) {
  const double sh = std::sin(h), ch = std::cos(h), sp = std::sin(p), cp = std::cos(p);
  // Level camera: x = (ch, 0, -sh), y(down) = (0, -1, 0), z = (sh, 0, ch); then pitch.
  const double lx[3] = {ch, 0, -sh}, ly[3] = {0, -1, 0}, lz[3] = {sh, 0, ch};
  for (int i = 0; i < 3; i++) {
    r[0 + i] = lx[i];
    r[3 + i] = ly[i] * cp - lz[i] * sp;
    r[6 + i] = ly[i] * sp + lz[i] * cp;
  }
}

Json box(const cv::Rect& r) { return Json(Json::Array{r.x, r.y, r.width, r.height}); }

const char* className(ActorKind k) {
  return objectClassName(k == ActorKind::Pedestrian ? ObjectClass::Pedestrian : ObjectClass::Vehicle);
}
const char* vehicleType(ActorKind k) {
  switch (k) {
    case ActorKind::Car: return vehicleTypeName(VehicleType::Car);
    case ActorKind::Bus: return vehicleTypeName(VehicleType::Bus);
    case ActorKind::Truck: return vehicleTypeName(VehicleType::Truck);
    default: return vehicleTypeName(VehicleType::None);
  }
}

}  // namespace

void kittiPose(const Pose2& first, const Pose2& p, const CameraMount& m, double out[12]) {
  double r0[9], rk[9];
  worldToCamera(first.heading, m.pitch, r0);
  worldToCamera(p.heading, m.pitch, rk);
  // Camera k to camera 0: R = R0 Rk^T, t = R0 (Ck - C0); the cameras share their height.
  const double dc[3] = {p.x - first.x, 0.0, p.z - first.z};
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      double s = 0;
      for (int k = 0; k < 3; k++) s += r0[i * 3 + k] * rk[j * 3 + k];
      out[i * 4 + j] = s;
    }
    out[i * 4 + 3] = r0[i * 3 + 0] * dc[0] + r0[i * 3 + 1] * dc[1] + r0[i * 3 + 2] * dc[2];
  }
}

std::string GroundTruthWriter::posesPath(const std::string& path) {
  const std::string ext = ".json";
  if (path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0)
    return path.substr(0, path.size() - ext.size()) + ".poses.txt";
  return path + ".poses.txt";
}

GroundTruthWriter::GroundTruthWriter(const std::string& path, const Drive& drive, const Intrinsics& k,
                                     const CameraMount& mount)
    : mount_(mount) {
  json_ = std::fopen(path.c_str(), "w");
  if (!json_) throw std::runtime_error("cannot write the ground truth to \"" + path + "\"");
  poses_ = std::fopen(posesPath(path).c_str(), "w");
  if (!poses_) {
    std::fclose(json_);
    json_ = nullptr;
    throw std::runtime_error("cannot write the poses to \"" + posesPath(path) + "\"");
  }
  Json head = Json::object();
  head["version"] = 1;
  head["generator"] = "ppd-sim";
  Json chapters = Json::array();
  for (std::size_t i = 0; i < drive.chapters().size(); i++) {
    const Scenario& s = drive.chapters()[i];
    Json c = Json::object();
    c["name"] = s.name;
    c["seed"] = double(s.seed);
    c["duration"] = drive.chapterDuration(i);
    chapters.push(std::move(c));
  }
  head["chapters"] = std::move(chapters);
  Json cam = Json::object();
  cam["width"] = k.width;
  cam["height"] = k.height;
  cam["fps"] = drive.fps();
  cam["fx"] = k.fx;
  cam["fy"] = k.fy;
  cam["cx"] = k.cx;
  cam["cy"] = k.cy;
  cam["height_m"] = mount.height;
  cam["pitch_deg"] = mount.pitch * 180.0 / M_PI;
  head["camera"] = std::move(cam);
  std::string text = head.dump();
  text.pop_back();  // reopen the object: frames stream in
  write(text + ",\"frames\":[\n");
}

GroundTruthWriter::~GroundTruthWriter() {
  if (json_) finish({});
}

void GroundTruthWriter::write(const std::string& s) {
  if (json_ && std::fwrite(s.data(), 1, s.size(), json_) != s.size()) ok_ = false;
}

void GroundTruthWriter::addUncapturedFrame(const FrameState& f) { writeFrame(f, nullptr); }

void GroundTruthWriter::addFrame(const FrameState& f, const std::vector<ObjectView>& views) { writeFrame(f, &views); }

void GroundTruthWriter::writeFrame(const FrameState& f, const std::vector<ObjectView>* captured) {
  if (!json_) return;
  static const std::vector<ObjectView> kNone;
  const std::vector<ObjectView>& views = captured ? *captured : kNone;
  Json fr = Json::object();
  fr["frame"] = double(f.index);
  fr["t"] = f.t;
  fr["chapter"] = f.chapter;
  Json ego = Json::object();
  ego["x"] = f.ego.pose.x;
  ego["z"] = f.ego.pose.z;
  ego["yaw"] = f.ego.pose.heading;
  ego["speed"] = f.ego.speed;
  ego["accel_long"] = f.ego.accel_long;
  ego["accel_lat"] = f.ego.accel_lat;
  ego["yaw_rate"] = f.ego.yaw_rate;
  ego["distance"] = f.ego.distance;
  ego["lane"] = f.ego.lane;
  fr["ego"] = std::move(ego);
  Json objs = Json::array();
  for (const ObjectView& v : views) {
    const ObjectState* o = nullptr;
    for (const ObjectState& c : f.objects)
      if (c.index == v.index) o = &c;
    if (!o) continue;
    Json j = Json::object();
    j["index"] = o->index;
    j["id"] = o->id;
    j["class"] = className(o->kind);
    j["vehicle_type"] = vehicleType(o->kind);
    j["box"] = box(v.box);
    j["visible_box"] = box(v.visible_box);
    j["occlusion"] = v.occlusion;
    j["ego_x"] = v.ego_x;
    j["ego_z"] = v.ego_z;
    j["height"] = o->height;
    j["range"] = v.range;
    j["world_x"] = o->pose.x;
    j["world_z"] = o->pose.z;
    j["heading"] = o->pose.heading;
    j["speed"] = o->speed;
    objs.push(std::move(j));
  }
  fr["objects"] = std::move(objs);
  if (!captured) fr["captured"] = false;
  write((first_frame_ ? "" : ",\n") + fr.dump());
  first_frame_ = false;

  if (!have_origin_) {
    origin_[0] = f.ego.pose.x;
    origin_[1] = f.ego.pose.z;
    origin_[2] = f.ego.pose.heading;
    have_origin_ = true;
  }
  double pose[12];
  kittiPose(Pose2{origin_[0], origin_[1], origin_[2]}, f.ego.pose, mount_, pose);
  for (int i = 0; i < 12; i++)
    if (std::fprintf(poses_, i < 11 ? "%.9e " : "%.9e\n", pose[i]) < 0) ok_ = false;
}

void GroundTruthWriter::finish(const std::vector<LabelledEvent>& events) {
  if (!json_) return;
  Json evs = Json::array();
  for (const LabelledEvent& e : events) {
    Json j = Json::object();
    j["type"] = e.type;
    j["first_frame"] = double(e.first_frame);
    j["last_frame"] = double(e.last_frame);
    j["start"] = e.t_start;
    j["end"] = e.t_end;
    Json actors = Json::array();
    for (const std::string& a : e.actors) actors.push(a);
    j["actors"] = std::move(actors);
    Json idx = Json::array();
    for (int i : e.actor_indices) idx.push(i);
    j["actor_indices"] = std::move(idx);
    j["cause"] = e.cause;
    j["mean_speed"] = e.mean_speed;
    j["distance"] = e.distance;
    j["start_x"] = e.start.x;
    j["start_z"] = e.start.z;
    j["end_x"] = e.end.x;
    j["end_z"] = e.end.z;
    j["stop_distance"] = e.stop_distance;
    j["peak_deceleration"] = e.peak_deceleration;
    evs.push(std::move(j));
  }
  write("\n],\"events\":" + evs.dump() + "}\n");
  if (std::fclose(json_) != 0) ok_ = false;
  json_ = nullptr;
  if (poses_ && std::fclose(poses_) != 0) ok_ = false;
  poses_ = nullptr;
}

}  // namespace ppd::sim

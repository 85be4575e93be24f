// The simulated world over time: road geometry, and the state of the ego car
// and every actor at each frame of a drive.
#pragma once

#include "ppd/sim/scenario.hpp"

#include <memory>
#include <string>
#include <vector>

namespace ppd::sim {

// A place and heading on the ground of the drive frame (the ego pose at the
// start): x right, z forward; heading 0 along +z, positive towards +x (right).
struct Pose2 {
  double x = 0, z = 0, heading = 0;
};

// The road's centreline as a chain of straights and arcs, starting at `origin`.
// s is the arc length along it (negative: the straight before the start),
// d the offset to the right of it.
class Road {
 public:
  Road() = default;
  Road(const RoadSpec& spec, const Pose2& origin);

  Pose2 centre(double s) const;
  double curvature(double s) const;
  // The point d metres right of the centreline at s, heading along the road.
  Pose2 at(double s, double d) const;
  // Lateral offset of a lane's centre: lanes 0.. in the ego's direction
  // (0 rightmost), -1, -2 .. oncoming (-1 nearest the centre line).
  double laneOffset(int lane) const;
  // Offsets of the road's edges (kerbs): left is negative.
  double leftKerb() const;
  double rightKerb() const;
  const RoadSpec& spec() const { return spec_; }
  // Road coordinates (s, d) of the world point (x, z), looking near s_hint
  // (within `window` metres of road either way).
  void project(double x, double z, double s_hint, double window, double& s, double& d) const;
  // The road from `s` on replaced by `next`'s segments, the part before kept.
  Road continuedWith(double s, const RoadSpec& next) const;

 private:
  struct Piece {
    double s0, length, curvature;
    Pose2 start;
    double sin_h = 0, cos_h = 1;  // of start.heading, for project()
  };
  void addPiece(double s0, double length, double curvature, const Pose2& start);
  const Piece& pieceAt(double s) const;
  RoadSpec spec_;
  std::vector<Piece> pieces_;  // the last is the endless straight
};

struct ObjectState {
  int index = 0;  // unique within the drive
  std::string id;
  ActorKind kind = ActorKind::Car;
  double length = 0, width = 0, height = 0;
  uint32_t colour = 0;
  int texture = -1;
  double s = 0, d = 0;  // road coordinates
  bool oncoming = false;
  Pose2 pose;            // world pose of the centre of its footprint
  double vx = 0, vz = 0;  // world velocity, m/s
  double speed = 0;
  double walk_phase = 0;  // pedestrians: gait cycle, radians
};

struct EgoState {
  double s = 0, d = 0;
  Pose2 pose;  // world pose of the camera's ground point
  double speed = 0;        // m/s
  double accel_long = 0;   // m/s²
  double accel_lat = 0;    // m/s², positive to the right
  double yaw_rate = 0;     // rad/s, positive turning right
  double distance = 0;     // travelled since the drive start, m
  int lane = 0;
};

struct FrameState {
  long long index = 0;
  double t = 0;  // seconds since the drive start
  int chapter = 0;
  EgoState ego;
  std::vector<ObjectState> objects;
};

// A simulated chapter: the frames of one scenario, from a given ego state.
struct ChapterTrajectory {
  Road road;
  std::vector<FrameState> frames;
  double t0 = 0;  // drive time of the first frame
  // The ego one frame after the last: where the next chapter's first frame is
  // (starting it at the last frame's state would show the same pose twice).
  EgoState next_ego;
};

// Where the ego car is when a chapter starts.
struct ChapterStart {
  double t0 = 0;               // drive time of the chapter's first frame
  long long first_frame = 0;   // its frame number in the drive
  int first_object = 0;        // object numbers of this chapter start here
  double ego_s = 0;            // ego position along `road`
  double ego_speed = -1;       // -1: the scenario's own starting speed
  double ego_distance = 0;     // travelled before the chapter
};

// A chapter entered at a speed other than its scenario's opens with a lead-in:
// the ego eases to that speed at 1.5 m/s² on a straight, and the scenario (its
// road, its actors and their timed triggers, the ego's plan) starts after it,
// as it would on its own. Starting the actors' clocks with the chapter instead
// mistimed every interaction: on a drive the ego could reach a stopped car
// before its own plan said to brake, and drive through it.
struct LeadIn {
  long long frames = 0;  // whole frames, so that the scenario starts on one
  double distance = 0;   // m the ego covers in them: the straight before the scenario's road
};
LeadIn leadIn(const Scenario& scenario, double entry_speed, double fps);

// Simulates `scenario` on `road` for its duration at `fps`, after its lead-in
// when `start` has an ego speed (`road` must then begin with that straight).
ChapterTrajectory simulateChapter(const Scenario& scenario, const Road& road, double fps,
                                  const ChapterStart& start);

}  // namespace ppd::sim

// The vocabulary every module of lib/ shares, written once: what a road user
// is (its class and vehicle type) and the driving events' type names. The
// numbers and names are those of the metadata library's PpdObjectClass and
// PpdVehicleType and their GEnum nicks (the public form, in the metas, the
// diary and the JSON records); the event names are those of the events
// model, the simulator's labels and the diary.
#pragma once

#include <cstdint>
#include <string>

namespace ppd {

enum class ObjectClass : uint8_t { None = 0, Pedestrian = 1, Vehicle = 2, Cyclist = 3 };
enum class VehicleType : uint8_t { None = 0, Car = 1, Bus = 2, Truck = 3 };

// "none", "pedestrian", "vehicle", "cyclist"; "none" for a value out of range.
const char* objectClassName(ObjectClass c);
// "none", "car", "bus", "truck"; "none" for a value out of range.
const char* vehicleTypeName(VehicleType v);
// The class named so; false (and `c` untouched) for a name that is none of them.
bool objectClassFromName(const std::string& name, ObjectClass& c);

// The driving events' type names.
namespace event_type {
constexpr const char* kLongStopping = "long-stopping";
constexpr const char* kOvertake = "overtake";
constexpr const char* kOvertaken = "overtaken";
constexpr const char* kSuddenAcceleration = "sudden-acceleration";
constexpr const char* kSuddenStop = "sudden-stop";
constexpr const char* kSuddenStopPedestrian = "sudden-stop-pedestrian";
constexpr const char* kSuddenStopVehicle = "sudden-stop-vehicle";
constexpr const char* kCutIn = "cut-in";
constexpr const char* kTailgating = "tailgating";
constexpr const char* kNearCollision = "near-collision";
constexpr const char* kHarshLeftTurn = "harsh-left-turn";
}  // namespace event_type

}  // namespace ppd

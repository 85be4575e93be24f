#include "ppd/vocabulary.hpp"

namespace ppd {

const char* objectClassName(ObjectClass c) {
  switch (c) {
    case ObjectClass::None: return "none";
    case ObjectClass::Pedestrian: return "pedestrian";
    case ObjectClass::Vehicle: return "vehicle";
    case ObjectClass::Cyclist: return "cyclist";
  }
  return "none";
}

const char* vehicleTypeName(VehicleType v) {
  switch (v) {
    case VehicleType::None: return "none";
    case VehicleType::Car: return "car";
    case VehicleType::Bus: return "bus";
    case VehicleType::Truck: return "truck";
  }
  return "none";
}

bool objectClassFromName(const std::string& name, ObjectClass& c) {
  for (ObjectClass k : {ObjectClass::None, ObjectClass::Pedestrian, ObjectClass::Vehicle, ObjectClass::Cyclist})
    if (name == objectClassName(k)) {
      c = k;
      return true;
    }
  return false;
}

}  // namespace ppd

#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

const char* grasp_type_name(GraspType type) {
  switch (type) {
    case GraspType::kPower: return "power";
    case GraspType::kPrecision: return "precision";
    case GraspType::kSide: return "side";
    case GraspType::kOther: return "other";
    case GraspType::kNone: return "none";
  }
  return "?";
}

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess: return "success";
    case Outcome::kReach1Failed: return "reach1_failed";
    case Outcome::kNoContact: return "no_contact";
    case Outcome::kTooFewContacts: return "too_few_contacts";
    case Outcome::kObjectBehindPalm: return "object_behind_palm";
    case Outcome::kUnstable: return "unstable";
    case Outcome::kHandInObject: return "hand_in_object";
  }
  return "?";
}

}  // namespace ilgm::sim

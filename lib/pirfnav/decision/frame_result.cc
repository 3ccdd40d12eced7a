#include "pirfnav/decision/frame_result.h"

namespace pirfnav {

const char* DecisionName(Decision d) {
  switch (d) {
    case Decision::kNewPlace: return "new_place";
    case Decision::kLoopClosure: return "loop_closure";
    case Decision::kBadImage: return "bad_image";
  }
  return "?";
}

const char* ReasonName(Reason r) {
  switch (r) {
    case Reason::kAccepted: return "accepted";
    case Reason::kNotEnoughPirfs: return "not_enough_pirfs";
    case Reason::kNoCandidates: return "no_candidates";
    case Reason::kVirtualWon: return "virtual_won";
    case Reason::kBelowTau1: return "below_tau1";
    case Reason::kRejectedByTau2: return "rejected_by_tau2";
    case Reason::kFeatureError: return "feature_error";
    case Reason::kRejectedByGeometry: return "rejected_by_geometry";
  }
  return "?";
}

const char* StoreOutcomeName(StoreOutcome s) {
  switch (s) {
    case StoreOutcome::kAdded: return "added";
    case StoreOutcome::kDiscarded: return "discarded";
    case StoreOutcome::kNotStored: return "not_stored";
    case StoreOutcome::kStoreFull: return "store_full";
    case StoreOutcome::kMerged: return "merged";
  }
  return "?";
}

}  // namespace pirfnav

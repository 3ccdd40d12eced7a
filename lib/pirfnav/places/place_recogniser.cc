#include "pirfnav/places/place_recogniser.h"

#include "pirfnav/core/descriptor_search.h"

namespace pirfnav {

double Confidence(int votes, int other_votes, bool share) {
  if (votes <= 0) return 0.0;
  const int denominator = share ? votes + other_votes : other_votes;
  return static_cast<double>(votes) /
         static_cast<double>(denominator > 0 ? denominator : 1);
}

StepReliability ComputeReliability(const int* places, const double* confidences,
                                   int n, double omega1, double omega2) {
  StepReliability r;
  if (n <= 0) return r;
  // n is a step (tens of images): count per distinct place by rescanning.
  double best_conf = 0.0;
  for (int i = 0; i < n; ++i) {
    const int p = places[i];
    if (p < 0) continue;
    int count = 0;
    double conf = 0.0;
    bool seen_before = false;
    for (int k = 0; k < n; ++k) {
      if (places[k] != p) continue;
      if (k < i) seen_before = true;
      ++count;
      conf += confidences[k];
    }
    if (seen_before) continue;
    const bool better =
        count > r.images ||
        (count == r.images && (conf > best_conf || (conf == best_conf && p < r.place)));
    if (r.place < 0 || better) {
      r.place = p;
      r.images = count;
      best_conf = conf;
    }
  }
  if (r.place < 0) return r;
  r.score = (omega1 * r.images + omega2 * best_conf) / n;
  return r;
}

bool PlaceRecogniser::Carve(Arena* arena) {
  const auto places = static_cast<std::size_t>(config_.place_max_places);
  const auto step = static_cast<std::size_t>(config_.place_max_step_images);
  bool ok = store_.Init(arena, config_.place_max_places, config_.place_max_stored_pirfs);
  ok = builder_.Init(arena, config_) && ok;
  ok = search_.Init(arena) && ok;
  votes_ = arena->Take<int>(places);
  overall_ = arena->Take<NearestTwo>(static_cast<std::size_t>(config_.max_keypoints));
  step_places_ = arena->Take<int>(step);
  step_conf_ = arena->Take<double>(step);
  return ok && votes_ && overall_ && step_places_ && step_conf_;
}

Result<std::size_t> PlaceRecogniser::Budget(const Config& config) {
  Status s = Validate(config);
  if (!s.ok()) return s;
  PlaceRecogniser sizing;
  sizing.config_ = config;
  Arena arena;
  arena.BeginSizing();
  sizing.Carve(&arena);
  return arena.used();
}

Status PlaceRecogniser::Init(const Config& config) {
  initialised_ = false;
  Result<std::size_t> budget = Budget(config);
  PIRFNAV_TRY(budget.status());
  config_ = config;
  PIRFNAV_TRY(arena_.Allocate(budget.value()));
  if (!Carve(&arena_)) {
    return Status::Error(StatusCode::kInternal,
                         "PlaceRecogniser: arena too small (sizing bug)");
  }
  bytes_ = budget.value();
  const double tau = config.place_tau;
  min_cos_ = static_cast<float>(1.0 - tau * tau / 2.0);
  tau_ = static_cast<float>(tau);
  lone_second_angle_ =
      static_cast<float>(config.lone_second_angle_deg * 3.14159265358979 / 180.0);
  initialised_ = true;
  Reset();
  return Status::Ok();
}

void PlaceRecogniser::Reset() {
  if (!initialised_) return;
  store_.Clear();
  builder_.Begin();
  step_images_ = 0;
  mode_ = Mode::kIdle;
}

Status PlaceRecogniser::Ready(Mode want, const char* call) const {
  if (!initialised_) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "PlaceRecogniser::%s called before Init", call);
  }
  if (mode_ != want) {
    static const char* const kNames[] = {"no place or step", "a place (BeginPlace)",
                                         "a step (BeginStep)"};
    return Status::Error(StatusCode::kFailedPrecondition,
                         "PlaceRecogniser::%s needs %s open, but %s is", call,
                         kNames[static_cast<int>(want)],
                         kNames[static_cast<int>(mode_)]);
  }
  return Status::Ok();
}

Status PlaceRecogniser::BeginPlace() {
  PIRFNAV_TRY(Ready(Mode::kIdle, "BeginPlace"));
  builder_.Begin();
  mode_ = Mode::kPlace;
  return Status::Ok();
}

Status PlaceRecogniser::AddPlaceImage(const Descriptor* descriptors, int n) {
  PIRFNAV_TRY(Ready(Mode::kPlace, "AddPlaceImage"));
  return builder_.AddImage(descriptors, n);
}

Status PlaceRecogniser::AddDictionary(bool allow_reduction, int* id,
                                      std::uint32_t* reduced) {
  const int n = builder_.size();
  if (store_.places() >= store_.max_places()) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "config.place_max_places = %d is full: no room for "
                         "another place", store_.max_places());
  }
  if (!store_.CanAdd(n) && allow_reduction && config_.place_reduction_rate > 0.0) {
    *reduced += store_.Reduce(config_.place_reduction_rate,
                              config_.place_reduce_per_place);
  }
  if (!store_.CanAdd(n)) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "config.place_max_stored_pirfs = %u is full: %u stored, "
                         "the new dictionary has %d",
                         store_.max_pirfs(), store_.total_pirfs(), n);
  }
  *id = store_.Add(builder_.pirfs(), n);
  return Status::Ok();
}

Result<int> PlaceRecogniser::EndPlace() {
  PIRFNAV_TRY(Ready(Mode::kPlace, "EndPlace"));
  mode_ = Mode::kIdle;
  PIRFNAV_TRY(builder_.Finish());
  if (builder_.images() < 2) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "empty place: %d image(s); a PIRF needs at least 2 "
                         "sequential images", builder_.images());
  }
  if (builder_.size() == 0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "empty place: no feature was tracked through %d "
                         "sequential images of its %d (no PIRF)",
                         builder_.images() < config_.place_window
                             ? builder_.images() : config_.place_window,
                         builder_.images());
  }
  int id = -1;
  std::uint32_t reduced = 0;
  PIRFNAV_TRY(AddDictionary(false, &id, &reduced));
  return id;
}

void PlaceRecogniser::Vote(const Descriptor* descriptors, int n,
                           bool record_hits, ImageRecognition* out) {
  const int places = store_.places();
  for (int p = 0; p < places; ++p) votes_[p] = 0;
  if (n > config_.max_keypoints) n = config_.max_keypoints;
  const int rule = config_.place_vote_rule;
  if (rule == 2) {
    for (int q = 0; q < n; ++q) overall_[q] = NearestTwo{};
  }
  auto vote = [&](int place, const NearestTwo& nearest) {
    ++votes_[place];
    if (record_hits) store_.AddHit(static_cast<std::uint32_t>(nearest.best_index));
  };
  SearchNearestTwo(
      descriptors, n, store_.pirfs(), store_.group_begin(), places, nullptr,
      search_.dots, search_.state, [&](int place, int q, const NearestTwo& nearest) {
        if (nearest.best_index < 0) return;
        if (rule == 0) {
          // eq. 3.3 as printed: min_j |z - psi_j| < tau.
          if (nearest.best > min_cos_) vote(place, nearest);
        } else if (rule == 1) {
          // 3.3.1's matching criterion inside this dictionary.
          if (PassesAngleRatio(nearest, tau_, lone_second_angle_)) vote(place, nearest);
        } else {
          // The nearest PIRF overall against the nearest of every *other*
          // dictionary: Algorithm 1 repeats a feature tracked through more
          // than W images in several sub-places of one place, so a second
          // nearest taken inside the same place would be its own near copy.
          NearestTwo& all = overall_[q];
          if (nearest.best > all.best) {
            all.second = all.best;
            all.best = nearest.best;
            all.best_index = nearest.best_index;
          } else if (nearest.best > all.second) {
            all.second = nearest.best;
          }
        }
      });
  if (rule == 2) {
    for (int q = 0; q < n; ++q) {
      const NearestTwo& all = overall_[q];
      if (PassesAngleRatio(all, tau_, lone_second_angle_)) {
        vote(store_.place_of(static_cast<std::uint32_t>(all.best_index)), all);
      }
    }
  }
  ImageRecognition r;
  r.n_descriptors = n;
  int total = 0;
  for (int p = 0; p < places; ++p) {
    total += votes_[p];
    if (votes_[p] > r.votes) {  // strict: ties keep the lower id
      r.votes = votes_[p];
      r.place = p;
    }
  }
  r.other_votes = total - r.votes;
  r.confidence = Confidence(r.votes, r.other_votes, config_.place_confidence_share);
  *out = r;
}

namespace {
Status CheckDescriptors(const Descriptor* descriptors, int n, const char* call) {
  if (n < 0 || (n > 0 && descriptors == nullptr)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PlaceRecogniser::%s: bad descriptors (n = %d)", call, n);
  }
  return Status::Ok();
}
}  // namespace

Status PlaceRecogniser::Recognise(const Descriptor* descriptors, int n,
                                  ImageRecognition* out) {
  PIRFNAV_TRY(Ready(Mode::kIdle, "Recognise"));
  PIRFNAV_TRY(CheckDescriptors(descriptors, n, "Recognise"));
  Vote(descriptors, n, false, out);
  return Status::Ok();
}

Status PlaceRecogniser::ScoreImage(const Descriptor* descriptors, int n,
                                   int right_place, ImageRecognition* out) {
  PIRFNAV_TRY(Ready(Mode::kIdle, "ScoreImage"));
  PIRFNAV_TRY(CheckDescriptors(descriptors, n, "ScoreImage"));
  if (right_place < 0 || right_place >= store_.places()) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PlaceRecogniser::ScoreImage: place %d does not exist "
                         "(%d places)", right_place, store_.places());
  }
  Vote(descriptors, n, true, out);
  store_.CommitHits(right_place);
  return Status::Ok();
}

Result<std::uint32_t> PlaceRecogniser::Reduce(double rate) {
  PIRFNAV_TRY(Ready(Mode::kIdle, "Reduce"));
  if (!(rate >= 0.0 && rate <= 1.0)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PlaceRecogniser::Reduce: rate %g is outside [0, 1]", rate);
  }
  return store_.Reduce(rate, config_.place_reduce_per_place);
}

Status PlaceRecogniser::BeginStep() {
  PIRFNAV_TRY(Ready(Mode::kIdle, "BeginStep"));
  builder_.Begin();
  step_images_ = 0;
  step_hits_ = config_.place_online_scoring;
  mode_ = Mode::kStep;
  return Status::Ok();
}

Status PlaceRecogniser::AddStepImage(const Descriptor* descriptors, int n,
                                     ImageRecognition* out) {
  PIRFNAV_TRY(Ready(Mode::kStep, "AddStepImage"));
  PIRFNAV_TRY(CheckDescriptors(descriptors, n, "AddStepImage"));
  if (step_images_ >= config_.place_max_step_images) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "config.place_max_step_images = %d is full: the step "
                         "has no room for another image",
                         config_.place_max_step_images);
  }
  Vote(descriptors, n, step_hits_, out);
  step_places_[step_images_] = out->place;
  step_conf_[step_images_] = out->confidence;
  ++step_images_;
  // D^new is extracted while the step runs; a dictionary overflow only
  // matters if the step becomes a new place, so it is reported by EndStep.
  builder_.AddImage(descriptors, n).IgnoreError();
  return Status::Ok();
}

Status PlaceRecogniser::EndStep(StepDecision* out) {
  PIRFNAV_TRY(Ready(Mode::kStep, "EndStep"));
  mode_ = Mode::kIdle;
  StepDecision d;
  d.n_images = step_images_;
  if (step_images_ < 2) {
    if (step_hits_) store_.ClearHits();
    *out = d;
    return Status::Error(StatusCode::kInvalidArgument,
                         "robot step of %d image(s): a step needs n >= 2 (thesis "
                         "3.4)", step_images_);
  }
  d.reliability = ComputeReliability(step_places_, step_conf_, step_images_,
                                     config_.place_omega1, config_.place_omega2);
  d.recognised = d.reliability.place >= 0 && d.reliability.score > config_.place_r_theta;
  if (d.recognised) {
    if (step_hits_) store_.CommitHits(d.reliability.place);
    *out = d;
    return Status::Ok();
  }
  if (step_hits_) store_.ClearHits();
  Status built = builder_.Finish();
  if (!built.ok()) {
    *out = d;
    return built;
  }
  if (builder_.size() == 0) {
    d.no_dictionary = true;
    *out = d;
    return Status::Ok();
  }
  Status added = AddDictionary(true, &d.new_place, &d.reduced);
  if (added.ok()) d.new_place_pirfs = builder_.size();
  *out = d;
  return added;
}

}  // namespace pirfnav

#include "pirfnav/pirfnav.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <Eigen/Core>

namespace pirfnav {
namespace {

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - start)
      .count();
}

// The width of the view when the caller does not give it: the span of the
// frame's keypoints (a frame whose keypoints span less than its image is
// judged more strictly by the shift limit, never less). Non-finite
// positions are left out.
float KeypointSpan(const ImagePoint* points, int n) {
  float lo = std::numeric_limits<float>::infinity();
  float hi = -lo;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(points[i].x)) continue;
    lo = std::min(lo, points[i].x);
    hi = std::max(hi, points[i].x);
  }
  return hi > lo ? hi - lo : 0.f;
}

}  // namespace

void MemoryBudget::Print(std::FILE* out) const {
  char index_part[48] = "";
  if (index > 0) std::snprintf(index_part, sizeof index_part, "index %zu B, ", index);
  char sets_part[64] = "";
  if (verification_sets > 0) {
    std::snprintf(sets_part, sizeof sets_part, "verification sets %zu B, ", verification_sets);
  }
  char forgetting_part[48] = "";
  if (forgetting > 0) {
    std::snprintf(forgetting_part, sizeof forgetting_part, "forgetting %zu B, ", forgetting);
  }
  std::fprintf(out,
               "memory: window %zu B, locations %zu B, PIRF store %zu B, %s%s"
               "virtual location %zu B, %sscratch %zu B, total %zu B (%.1f MiB)\n",
               window, locations, pirf_store, index_part, sets_part, virtual_location,
               forgetting_part, scratch, total,
               static_cast<double>(total) / (1024.0 * 1024.0));
}

// One carving routine serves both sizing and filling, so the budget can
// never disagree with what Init takes.
Status PirfNav::Carve(Arena* arena, MemoryBudget* budget) {
  bool ok = true;
  std::size_t mark = arena->used();
  auto part = [&](std::size_t* field) {
    *field += arena->used() - mark;
    mark = arena->used();
  };
  ok = window_.Init(arena, config_.window_max, config_.max_keypoints) && ok;
  part(&budget->window);
  MapStoreOptions store;
  store.compact = config_.compact_store || config_.pirf_index;
  store.index = config_.pirf_index;
  if (UsesVerificationSets(config_)) {
    store.keypoint_capacity = static_cast<std::uint32_t>(config_.geom_keypoint_store);
    if (config_.geom_bad_image_views) store.view_keypoints = config_.geom_keypoints;
  }
  ok = map_.Init(arena, config_.max_locations, config_.max_stored_pirfs, store) && ok;
  part(&budget->pirf_store);
  budget->verification_sets = map_.sets_bytes();
  budget->pirf_store -= map_.sets_bytes();
  ok = virtual_.Init(arena, config_.virtual_capacity,
                     config_.virtual_samples_per_model,
                     static_cast<std::uint64_t>(config_.seed)) && ok;
  virtual_.set_sample_fraction(config_.virtual_sample_fraction);
  part(&budget->virtual_location);
  ok = search_.Init(arena) && ok;
  if (config_.compact_sequential) {
    ok = compact_matcher_.Init(arena, config_.max_keypoints) && ok;
  }
  ok = extractor_.Init(arena, config_) && ok;
  ok = detector_.Init(arena, config_) && ok;
  const std::size_t before_forgetting = arena->used();
  ok = forgetting_.Init(arena, config_) && ok;
  budget->forgetting = arena->used() - before_forgetting;
  model_ = arena->Take<Descriptor>(
      static_cast<std::size_t>(config_.max_pirfs_per_image));
  ok = model_ != nullptr && ok;
  points_ = arena->Take<ImagePoint>(static_cast<std::size_t>(config_.max_keypoints));
  model_features_ = arena->Take<int>(static_cast<std::size_t>(config_.max_pirfs_per_image));
  model_points_ = arena->Take<ImagePoint>(static_cast<std::size_t>(config_.max_pirfs_per_image));
  stored_points_ = arena->Take<StoredPoint>(static_cast<std::size_t>(config_.max_pirfs_per_image));
  ok = points_ && model_features_ && model_points_ && stored_points_ && ok;
  raw_model_ = nullptr;
  raw_points_ = nullptr;
  if (config_.bad_image_query && config_.geom_verify && config_.thin_query_pirfs > 0) {
    raw_model_ = arena->Take<Descriptor>(static_cast<std::size_t>(config_.max_pirfs_per_image));
    raw_points_ = arena->Take<ImagePoint>(static_cast<std::size_t>(config_.max_pirfs_per_image));
    ok = raw_model_ && raw_points_ && ok;
  }
  merge_ = nullptr;
  if (config_.model_update) {
    merge_ = arena->Take<Descriptor>(
        static_cast<std::size_t>(config_.max_pirfs_per_image));
    ok = merge_ != nullptr && ok;
  }
  part(&budget->scratch);
  // The location records (with group_begin and ordinals) are small; report
  // them apart from the PIRFs (and their scores).
  const std::size_t records =
      static_cast<std::size_t>(config_.max_locations) *
      (sizeof(Location) + 2 * sizeof(std::uint32_t)) + sizeof(std::uint32_t);
  budget->locations = records;
  budget->pirf_store -= records < budget->pirf_store ? records : 0;
  // The index (in the map) and its search scratch (in the detector).
  budget->index = map_.index_bytes() + detector_.index_scratch_bytes();
  budget->pirf_store -= map_.index_bytes();
  budget->scratch -= detector_.index_scratch_bytes();
  budget->scratch -= budget->forgetting;
  budget->total = arena->used();
  if (!ok) {
    return Status::Error(StatusCode::kInternal,
                         "arena too small while carving stores (sizing bug)");
  }
  return Status::Ok();
}

Result<MemoryBudget> PirfNav::Budget(const Config& config) {
  Status s = Validate(config);
  if (!s.ok()) return s;
  PirfNav sizing;
  sizing.config_ = config;
  Arena arena;
  arena.BeginSizing();
  MemoryBudget budget;
  sizing.Carve(&arena, &budget).IgnoreError();  // sizing pass: no storage
  return budget;
}

Status PirfNav::Init(const Config& config) {
  return InitInto(config, nullptr, 0);
}

Status PirfNav::Init(const Config& config, void* buffer, std::size_t bytes) {
  if (buffer == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PirfNav::Init: external buffer is null");
  }
  return InitInto(config, buffer, bytes);
}

Status PirfNav::InitInto(const Config& config, void* buffer,
                         std::size_t bytes) {
  initialised_ = false;
  Result<MemoryBudget> budget = Budget(config);
  PIRFNAV_TRY(budget.status());
  const std::size_t needed = budget.value().total;
  if (buffer != nullptr && bytes < needed) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "buffer of %zu bytes is smaller than the %zu bytes "
                         "this config needs",
                         bytes, needed);
  }
  config_ = config;
  PIRFNAV_TRY(buffer != nullptr ? arena_.Adopt(buffer, bytes)
                                : arena_.Allocate(needed));
  budget_ = MemoryBudget{};
  PIRFNAV_TRY(Carve(&arena_, &budget_));
  budget_.total = needed;
  Reset();
  initialised_ = true;
  return Status::Ok();
}

void PirfNav::Reset() {
  window_.Clear();
  map_.Clear();
  virtual_.Reset(static_cast<std::uint64_t>(config_.seed));
  detector_.InvalidateVirtualCache();
  detector_.ClearTrack();
  compact_matcher_.Reset();
  forgetting_.ResetCounters();
  last_window_ = config_.window_initial;
  last_frame_ = -1;
  frames_processed_ = 0;
}

Status PirfNav::AddLocation(int source_frame, const Descriptor* pirfs,
                            int n_pirf) {
  return AddLocation(source_frame, pirfs, nullptr, n_pirf);
}

Status PirfNav::AddLocation(int source_frame, const Descriptor* pirfs,
                            const ImagePoint* points, int n_pirf) {
  if (!initialised_) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "PirfNav::AddLocation called before Init");
  }
  if (source_frame <= last_frame_) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "location frame %d does not follow %d", source_frame,
                         last_frame_);
  }
  if (pirfs == nullptr || n_pirf < 1 || n_pirf > config_.max_pirfs_per_image) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "location of %d PIRFs (allowed 1..%d)", n_pirf,
                         config_.max_pirfs_per_image);
  }
  FrameResult scratch;
  if (!StoreModel(source_frame, pirfs, points, n_pirf, nullptr, nullptr, 0, &scratch)) {
    return map_.Add(source_frame, pirfs, n_pirf);  // says which store is full
  }
  last_frame_ = source_frame;
  return Status::Ok();
}

bool PirfNav::StoreModel(int source_frame, const Descriptor* pirfs,
                         const ImagePoint* points, int n, const Descriptor* keypoints,
                         const ImagePoint* keypoint_points, int n_keypoints,
                         FrameResult* result) {
  if (!map_.Fits(n) && forgetting_.enabled()) {
    const ForgetOutcome f = forgetting_.MakeRoom(n, &map_, &virtual_);
    result->forgotten_locations = f.locations;
    result->removed_pirfs = f.pirfs;
    detector_.InvalidateVirtualCache();  // M_0 slots and store ids changed
  }
  const StoredPoint* stored = nullptr;
  if (points != nullptr) {
    for (int k = 0; k < n; ++k) stored_points_[k] = StoredPoint::From(points[k]);
    stored = stored_points_;
  }
  if (!map_.Add(source_frame, pirfs, stored, n).ok()) {
    result->store = StoreOutcome::kStoreFull;
    map_.DropHeldView();  // no location was made: the view goes to none
    return false;
  }
  result->store = StoreOutcome::kAdded;
  if (keypoints == nullptr || keypoint_points == nullptr) {
    map_.DropHeldView();  // a held view belongs to this location or to none
  } else {
    // The strongest of the frame's keypoints; when the pool is full the
    // sets of the least useful places go first, a forgetting slice at a
    // time (their PIRFs stay: they fall back to PIRF verification).
    const int k = std::min(n_keypoints, config_.geom_keypoints);
    const auto slice = static_cast<std::uint32_t>(
        std::ceil(config_.forget_fraction * config_.geom_keypoint_store));
    result->set_keypoints =
        map_.StoreKeypoints(keypoints, keypoint_points, k, slice, config_.forget_hit_frames);
  }
  virtual_.AddModelSamples(source_frame, map_.location(map_.size() - 1).first_pirf,
                           pirfs, n);
  return true;
}

void PirfNav::OnLoopClosure(int frame, int j, int n_pirf, FrameResult* result) {
  UpdatePirfScores(&map_, detector_.match_ids(), detector_.n_match_ids(), j,
                   config_.omega);
  map_.MarkSeen(j, frame);
  result->store = StoreOutcome::kDiscarded;
  if (merge_ == nullptr) return;
  // Model update (thesis 4.3.2.4 discards M_t): the PIRFs of M_t that
  // matched nothing in M_j are what the revisit saw that M_j lacks. They
  // join M_j in M_t's order (most stable chains first) as far as the
  // per-image cap and the store allow; no forgetting for a merge.
  const Location& loc = map_.location(j);
  int room = config_.max_pirfs_per_image - loc.n_pirf;
  const std::uint32_t free_pirfs = map_.pirf_capacity() - map_.stored_pirfs();
  if (static_cast<std::uint32_t>(room) > free_pirfs) room = static_cast<int>(free_pirfs);
  int k = 0;
  for (int q = 0; q < n_pirf && k < room; ++q) {
    if (!detector_.matched(j, q)) merge_[k++] = model_[q];
  }
  if (k == 0) return;
  const std::uint32_t at = map_.group_begin()[j + 1];
  map_.MergeInto(j, merge_, k);
  virtual_.ShiftStoreIds(at, static_cast<std::uint32_t>(k));
  detector_.InvalidateVirtualCache();  // the index path maps slots to ids
  result->store = StoreOutcome::kMerged;
  result->merged_pirfs = k;
}

Status PirfNav::ProcessFrame(int frame_index, const Descriptor* descriptors,
                             int n, FrameResult* result) {
  return ProcessFrame(frame_index, descriptors, nullptr, n, result);
}

Status PirfNav::ProcessFrame(int frame_index, const Descriptor* descriptors,
                             const ImagePoint* points, int n,
                             FrameResult* result) {
  return ProcessFrame(frame_index, descriptors, points, n, 0.f, result);
}

Status PirfNav::ProcessFrame(int frame_index, const Descriptor* descriptors,
                             const ImagePoint* points, int n, float image_width,
                             FrameResult* result) {
  return ProcessFrame(frame_index, descriptors, points, n, image_width, KeypointView{}, result);
}

Status PirfNav::ProcessFrame(int frame_index, const Descriptor* descriptors,
                             const ImagePoint* points, int n, float image_width,
                             const KeypointView& verify, FrameResult* result) {
  if (!initialised_) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "PirfNav::ProcessFrame called before Init");
  }
  if (frame_index <= last_frame_) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "frame index %d does not follow %d", frame_index,
                         last_frame_);
  }
  if (n < 0 || (n > 0 && descriptors == nullptr)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "frame %d: %d descriptors at %p", frame_index, n,
                         static_cast<const void*>(descriptors));
  }
  // Verification keypoints given (any pointer or a count) need both arrays;
  // given with count 0 is a detection that found nothing (a blank wide
  // frame), not a request for the frame's own keypoints.
  const bool verify_given =
      verify.descriptors != nullptr || verify.points != nullptr || verify.count != 0;
  if (verify_given &&
      (verify.count < 0 || verify.descriptors == nullptr || verify.points == nullptr)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "frame %d: %d verification keypoints at %p, positions at %p",
                         frame_index, verify.count,
                         static_cast<const void*>(verify.descriptors),
                         static_cast<const void*>(verify.points));
  }
  // Without positions nothing can be verified, so with geom_verify every
  // loop closure would be turned away while the call says Ok: an embedder
  // of the points-less overload would lose every closure without a word.
  // Refused before any state changes, so the caller can retry the frame.
  if (config_.geom_verify && points == nullptr && n > 0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "frame %d: geom_verify is on but no keypoint positions were "
                         "given; pass each keypoint's position, or set geom_verify 0",
                         frame_index);
  }
#ifdef EIGEN_RUNTIME_NO_MALLOC
  // Debug builds prove the claim: Eigen asserts if it allocates in here.
  struct NoMalloc {
    NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
    ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
  } no_malloc;
#endif
  *result = FrameResult{};
  result->frame = frame_index;
  last_frame_ = frame_index;
  ++frames_processed_;

  // A frame with fewer keypoints than n_pirf_min can never give n_pirf_min
  // PIRFs. It is a bad image; with skip_featureless_frames it also stays out
  // of the window, so a transient blank view (a wall, blur, a hand over the
  // lens) does not cut every chain: the next frame matches the last frame
  // that had content, as if the blank one had been dropped by the camera.
  auto start = std::chrono::steady_clock::now();
  if (config_.skip_featureless_frames && n < config_.n_pirf_min) {
    result->n_keypoints = n;
    result->decision = Decision::kBadImage;
    result->reason = Reason::kNotEnoughPirfs;
    result->store = StoreOutcome::kNotStored;
    FinishFrame(result, start);
    return Status::Ok();
  }

  // Sequential matching: I_t against I_{t-1} only.
  WindowFrame& current = window_.Push(frame_index);
  current.count = n < config_.max_keypoints ? n : config_.max_keypoints;
  std::memcpy(static_cast<void*>(current.descriptors), descriptors,
              static_cast<std::size_t>(current.count) * sizeof(Descriptor));
  // Only I_t's positions are needed: a PIRF's keypoint is where its chain
  // ends, in the newest frame.
  have_points_ = points != nullptr;
  if (have_points_) {
    std::memcpy(points_, points, static_cast<std::size_t>(current.count) * sizeof(ImagePoint));
  }
  // The keypoints verification sees: the frame's own, or those detected
  // apart for it (matched only if a location with a set is verified).
  KeypointView seen{current.descriptors, points_, current.count};
  if (verify_given) seen = verify;
  if (!have_points_) seen = KeypointView{};
  detector_.SetQueryKeypoints(seen.descriptors, seen.points, seen.count);
  detector_.SetViewWidth(!have_points_     ? 0.f
                         : image_width > 0.f ? image_width
                                             : KeypointSpan(points_, current.count));
  const WindowFrame* previous = window_.size() > 1 ? &window_.Back(1) : nullptr;
  result->n_keypoints = current.count;
  const float lone_angle =
      static_cast<float>(config_.lone_second_angle_deg * 3.14159265358979 / 180.0);
  result->n_sequential_matches =
      config_.compact_sequential
          ? compact_matcher_.Match(previous, &current, config_.window_max,
                                   static_cast<float>(config_.theta), lone_angle)
          : MatchSequential(previous, &current, config_.window_max,
                            static_cast<float>(config_.theta), lone_angle,
                            &search_);
  result->time.sequential_ms = MsSince(start);

  // PIRFs of I_t with the adaptive window.
  start = std::chrono::steady_clock::now();
  const PirfExtraction pirfs = extractor_.Extract(
      window_, config_.window_persist ? last_window_ : config_.window_initial,
      model_, model_features_);
  const ImagePoint* model_points = nullptr;  // no positions: nothing to verify
  if (have_points_) {
    for (int k = 0; k < pirfs.n_pirf; ++k) model_points_[k] = points_[model_features_[k]];
    model_points = model_points_;
  }
  last_window_ = pirfs.window;
  result->window = pirfs.window;
  result->n_pirf = pirfs.n_pirf;
  result->time.pirf_ms = MsSince(start);

  if (!pirfs.bad_image) {
    start = std::chrono::steady_clock::now();
    const Step1Result step1 =
        detector_.Step1(frame_index, model_, pirfs.n_pirf, map_, &virtual_);
    result->time.step1_ms = MsSince(start);

    start = std::chrono::steady_clock::now();
    detector_.Steps24(step1, map_, model_points, frame_index, result);
    if (result->decision != Decision::kLoopClosure && pirfs.n_pirf < config_.thin_query_pirfs &&
        raw_model_ != nullptr && have_points_ && current.count >= config_.geom_min_inliers &&
        QueryThinFrame(frame_index, current, result)) {
      map_.DropHeldView();
    } else if (result->decision == Decision::kLoopClosure) {
      map_.DropHeldView();
      OnLoopClosure(frame_index, result->matched_location, pirfs.n_pirf, result);
    } else {
      const bool sets = UsesVerificationSets(config_) && have_points_;
      StoreModel(frame_index, model_, model_points, pirfs.n_pirf,
                 sets ? seen.descriptors : nullptr, sets ? seen.points : nullptr,
                 seen.count, result);
    }
  } else {
    start = std::chrono::steady_clock::now();
    result->decision = Decision::kBadImage;
    result->reason = Reason::kNotEnoughPirfs;
    result->store = StoreOutcome::kNotStored;
    if (config_.bad_image_query && config_.geom_verify && have_points_ &&
        current.count >= config_.geom_min_inliers) {
      QueryBadImage(frame_index, current, result);
    }
    // Not a place of its own, but a view of one: held for the location
    // the next frame makes (VerificationSets, "Two views"), when it has
    // enough keypoints to pass the lowest bar of a keypoint fit.
    map_.DropHeldView();
    if (result->decision == Decision::kBadImage && have_points_ &&
        seen.count >= std::min(config_.geom_keypoint_min_inliers,
                               config_.geom_keypoint_track_min_inliers)) {
      result->held_keypoints = map_.HoldView(seen.descriptors, seen.points,
                                             std::min(seen.count, config_.geom_keypoints),
                                             frame_index);
    }
  }

  FinishFrame(result, start);
  return Status::Ok();
}

bool PirfNav::QueryRawKeypoints(int frame_index, const WindowFrame& current,
                                FrameResult* result) {
  // The frame may show a known place its PIRFs cannot (an abrupt turn cuts
  // the chains): its raw keypoints go through steps 1-4 and geometry as
  // M_t would. Up to max_pirfs_per_image of them, the longest chains first
  // (the most stable), then in the extractor's order.
  // Its own buffers when a thin frame's M_t must survive it; a bad image
  // has no M_t, so without thin-frame queries it borrows M_t's.
  Descriptor* model = raw_model_ != nullptr ? raw_model_ : model_;
  ImagePoint* points = raw_points_ != nullptr ? raw_points_ : model_points_;
  int n = 0;
  for (int len = config_.window_max; len >= 1 && n < config_.max_pirfs_per_image; --len) {
    for (int f = 0; f < current.count && n < config_.max_pirfs_per_image; ++f) {
      if (current.chain_len[f] != len) continue;
      model[n] = current.descriptors[f];
      points[n] = points_[f];
      ++n;
    }
  }
  const auto step1_start = std::chrono::steady_clock::now();
  const Step1Result step1 = detector_.Step1(frame_index, model, n, map_, &virtual_);
  // Step 1 time, not steps 2-4's (which FinishFrame measures around it).
  raw_step1_ms_ = MsSince(step1_start);
  result->time.step1_ms += raw_step1_ms_;
  detector_.Steps24(step1, map_, points, frame_index, result);
  result->raw_query = true;
  if (result->decision != Decision::kLoopClosure) return false;
  UpdatePirfScores(&map_, detector_.match_ids(), detector_.n_match_ids(),
                   result->matched_location, config_.omega);
  map_.MarkSeen(result->matched_location, frame_index);
  return true;
}

void PirfNav::QueryBadImage(int frame_index, const WindowFrame& current,
                            FrameResult* result) {
  // Nothing is stored whatever the answer: a bad image never becomes a
  // location (thesis 4.2).
  if (QueryRawKeypoints(frame_index, current, result)) {
    result->store = StoreOutcome::kNotStored;
    return;
  }
  // Not a closure: a bad image, as without the query (its reason kept in
  // raw_query_reason for diagnosis).
  result->raw_query_reason = result->reason;
  result->decision = Decision::kBadImage;
  result->reason = Reason::kNotEnoughPirfs;
  result->store = StoreOutcome::kNotStored;
}

bool PirfNav::QueryThinFrame(int frame_index, const WindowFrame& current,
                             FrameResult* result) {
  // A frame with few PIRFs is a thin model: ten PIRFs that match nothing
  // say little about where the robot is, while its raw keypoints may
  // verify. A closure found so is reported as any other (the frame is not
  // stored, as M_t of a closure is not; nor merged by model_update: the
  // raw keypoints are no PIRFs); otherwise the PIRFs' own outcome stands
  // and the frame is stored from it. The detector's step-1 state is then
  // the raw query's (PirfNav::detector() is diagnostics only).
  const FrameResult by_pirfs = *result;
  if (QueryRawKeypoints(frame_index, current, result)) {
    result->store = StoreOutcome::kDiscarded;
    return true;
  }
  const Reason raw_reason = result->reason;
  const StageTimes times = result->time;
  *result = by_pirfs;
  result->time = times;
  result->raw_query = true;
  result->raw_query_reason = raw_reason;
  return false;
}

void PirfNav::FinishFrame(FrameResult* result,
                          std::chrono::steady_clock::time_point start) {
  // M_0 is re-created every virtual_rebuild_period input frames.
  if (config_.virtual_rebuild_period > 0 &&
      frames_processed_ % config_.virtual_rebuild_period == 0) {
    virtual_.Rebuild(map_);
  }
  detector_.EndFrame(*result, map_);
  // The verification keypoints may be the caller's (KeypointView): not
  // kept past the call.
  detector_.SetQueryKeypoints(nullptr, nullptr, 0);
  result->n_locations = map_.size();
  result->n_stored_pirfs = map_.stored_pirfs();
  result->time.steps24_ms = MsSince(start) - result->time.geometry_ms - raw_step1_ms_;
  raw_step1_ms_ = 0.0;
}

}  // namespace pirfnav

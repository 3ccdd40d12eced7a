#include "place_labels.h"

#include "pirfnav/core/text_lines.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pirfnav {

Status LoadLabels(const char* path, std::vector<LabelledFrame>* out) {
  out->clear();
  return ForEachTextLine(path, "labels", [&](int line_no, char* text) {
    if (!std::strncmp(text, "frame,", 6)) return Status::Ok();  // header
    char* end = nullptr;
    const long frame = std::strtol(text, &end, 10);
    if (end == text || *end != ',' || frame < 0 || frame > 100000000L) {
      return Status::Error(StatusCode::kDataLoss,
                           "labels %s:%d: expected 'frame,place'", path, line_no);
    }
    const char* place = TrimBlanks(end + 1);
    if (*place == '\0') {
      return Status::Error(StatusCode::kDataLoss,
                           "labels %s:%d: frame %ld has no place", path,
                           line_no, frame);
    }
    if (!out->empty() && frame <= out->back().frame) {
      return Status::Error(StatusCode::kDataLoss,
                           "labels %s:%d: frame %ld after frame %d (frames "
                           "must increase)", path, line_no, frame,
                           out->back().frame);
    }
    out->push_back({static_cast<int>(frame), place});
    return Status::Ok();
  });
}

Status WriteLabels(const char* path, const std::vector<LabelledFrame>& labels,
                   const char* comment) {
  std::FILE* f = std::fopen(path, "w");
  if (f == nullptr) {
    return Status::Error(StatusCode::kNotFound, "cannot write %s: %s", path,
                         std::strerror(errno));
  }
  std::fprintf(f, "# %s\nframe,place\n", comment);
  for (const LabelledFrame& l : labels) std::fprintf(f, "%d,%s\n", l.frame, l.place.c_str());
  const bool ok = std::fclose(f) == 0;
  if (!ok) return Status::Error(StatusCode::kInternal, "cannot write %s", path);
  return Status::Ok();
}

Status LabelsFromGroundTruth(const GroundTruth& gt, int train_frames,
                             int frames_per_place,
                             std::vector<LabelledFrame>* train,
                             std::vector<LabelledFrame>* test) {
  if (train_frames < 2 || frames_per_place < 2) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "labels: need train_frames >= 2 and frames_per_place "
                         ">= 2 (got %d, %d)", train_frames, frames_per_place);
  }
  int n_places = train_frames / frames_per_place;
  if (train_frames % frames_per_place >= 2 || n_places == 0) ++n_places;
  std::vector<int> place_of(static_cast<std::size_t>(train_frames));
  for (int f = 0; f < train_frames; ++f) {
    const int p = f / frames_per_place;
    place_of[static_cast<std::size_t>(f)] = p < n_places ? p : n_places - 1;
  }
  return LabelsFromPartition(gt, place_of, train, test);
}

Status LabelsFromPartition(const GroundTruth& gt, const std::vector<int>& place_of,
                           std::vector<LabelledFrame>* train,
                           std::vector<LabelledFrame>* test) {
  const int train_frames = static_cast<int>(place_of.size());
  int n_places = 0;
  for (int p : place_of) {
    if (p < 0 || p > n_places) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "labels: places must be numbered 0, 1, ... in order (got %d)", p);
    }
    if (p == n_places) ++n_places;
  }
  if (train_frames < 2) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "labels: need train_frames >= 2 (got %d)", train_frames);
  }
  train->clear();
  test->clear();
  for (int f = 0; f < train_frames; ++f) {
    train->push_back({f, std::to_string(place_of[static_cast<std::size_t>(f)])});
  }
  std::vector<int> count(static_cast<std::size_t>(n_places));
  for (int q = train_frames; q <= gt.max_frame(); ++q) {
    std::fill(count.begin(), count.end(), 0);
    int best = -1;
    for (int r : gt.references(q)) {
      if (r < 0 || r >= train_frames) continue;
      const int p = place_of[static_cast<std::size_t>(r)];
      ++count[static_cast<std::size_t>(p)];
      if (best < 0 || count[p] > count[best] || (count[p] == count[best] && p < best)) best = p;
    }
    if (best >= 0) test->push_back({q, std::to_string(best)});
  }
  return Status::Ok();
}

std::vector<int> PartitionAtJunctions(const std::vector<bool>& junction, int min_frames) {
  const int n = static_cast<int>(junction.size());
  std::vector<int> place(static_cast<std::size_t>(n), 0);
  int current = 0;
  int size = 0;  // frames in the current place so far
  for (int f = 0; f < n; ++f) {
    const bool starts_run = f > 0 && junction[static_cast<std::size_t>(f)] &&
                            !junction[static_cast<std::size_t>(f - 1)];
    if (starts_run && size >= min_frames) {
      ++current;
      size = 0;
    }
    place[static_cast<std::size_t>(f)] = current;
    ++size;
  }
  // A last place that is too small joins the one before.
  if (current > 0 && size < min_frames) {
    for (int f = n - size; f < n; ++f) place[static_cast<std::size_t>(f)] = current - 1;
  }
  return place;
}

std::vector<std::vector<int>> CutSteps(const std::vector<LabelledFrame>& labels,
                                       int step) {
  std::vector<std::vector<int>> steps;
  const int n = static_cast<int>(labels.size());
  int run_begin = 0;
  for (int i = 1; i <= n; ++i) {
    const bool run_ends = i == n || labels[i].place != labels[i - 1].place ||
                          labels[i].frame != labels[i - 1].frame + 1;
    if (!run_ends) continue;
    const std::size_t first_step = steps.size();
    for (int b = run_begin; b < i; b += step) {
      const int e = b + step < i ? b + step : i;
      if (e - b == 1 && steps.size() > first_step) {
        steps.back().push_back(b);  // a lone remainder joins the step before
        continue;
      }
      std::vector<int> s;
      for (int k = b; k < e; ++k) s.push_back(k);
      steps.push_back(s);
    }
    run_begin = i;
  }
  return steps;
}

}  // namespace pirfnav

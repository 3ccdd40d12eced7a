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
  auto place_of = [&](int frame) {
    const int p = frame / frames_per_place;
    return p < n_places ? p : n_places - 1;
  };
  train->clear();
  test->clear();
  for (int f = 0; f < train_frames; ++f) train->push_back({f, std::to_string(place_of(f))});
  std::vector<int> count(static_cast<std::size_t>(n_places));
  for (int q = train_frames; q <= gt.max_frame(); ++q) {
    std::fill(count.begin(), count.end(), 0);
    int best = -1;
    for (int r : gt.references(q)) {
      if (r < 0 || r >= train_frames) continue;
      const int p = place_of(r);
      ++count[static_cast<std::size_t>(p)];
      if (best < 0 || count[p] > count[best] || (count[p] == count[best] && p < best)) best = p;
    }
    if (best >= 0) test->push_back({q, std::to_string(best)});
  }
  return Status::Ok();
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

// Place labels for pirfnav-places: the `frame,place` CSV, labels derived
// from a loop-closure ground truth, and robot-mode steps.
//
// Labels from ground truth (how the rtabmap sample is cut into places; the
// thesis cuts at junctions, this corridor has none we know of):
//  - frames [0, train_frames) are the first traverse: place = frame /
//    frames_per_place (a last place of fewer than 2 frames joins the one
//    before: a place needs 2 images for a PIRF);
//  - a later frame q is a test frame when the ground truth gives it at
//    least one reference r < train_frames; its place is the one most of
//    those references belong to (ties: the lower place). Later frames
//    without such a reference are new ground and left out.
#pragma once

#include <string>
#include <vector>

#include "evaluation.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

struct LabelledFrame {
  int frame = -1;
  std::string place;
};

// CSV lines "frame,place" (0-based frame index into FRAMES; '#' comments
// and a "frame,place" header allowed). Frames must be strictly increasing.
Status LoadLabels(const char* path, std::vector<LabelledFrame>* out);
Status WriteLabels(const char* path, const std::vector<LabelledFrame>& labels,
                   const char* comment);

Status LabelsFromGroundTruth(const GroundTruth& gt, int train_frames,
                             int frames_per_place,
                             std::vector<LabelledFrame>* train,
                             std::vector<LabelledFrame>* test);

// The same with the training places given per frame: place_of[f] for the
// training frames f < place_of.size(), numbered 0, 1, ... in order.
Status LabelsFromPartition(const GroundTruth& gt, const std::vector<int>& place_of,
                           std::vector<LabelledFrame>* train,
                           std::vector<LabelledFrame>* test);

// Places cut at junctions (thesis 3.4: the junction module "would signify
// the upper recognition system to set the partition boundary if it judged
// the image as that of a junction"): a new place begins at the first frame
// of each run of junction frames, so a junction's frames open the place
// that follows it. A cut that would leave the place before it with fewer
// than min_frames frames is skipped (a PIRF needs 2 images), and a last
// place that small joins the one before. Returns the place of each frame.
std::vector<int> PartitionAtJunctions(const std::vector<bool>& junction, int min_frames);

// Robot-mode steps over a labelled sequence: runs of consecutive frames
// (no gap) with the same place, cut into steps of `step` images; a
// remainder of one image joins the step before it in the same run (a step
// needs n >= 2). Returns index lists into `labels`.
std::vector<std::vector<int>> CutSteps(const std::vector<LabelledFrame>& labels,
                                       int step);

}  // namespace pirfnav

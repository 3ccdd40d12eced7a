// pirfnav-places' labels: the CSV, labels from a loop ground truth, steps.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "place_labels.h"

namespace pirfnav {
namespace {

std::vector<std::string> Places(const std::vector<LabelledFrame>& l) {
  std::vector<std::string> p;
  for (const auto& x : l) p.push_back(x.place);
  return p;
}

TEST_CASE("labels from ground truth: fixed-length places, test place by majority of references") {
  GroundTruth gt;
  gt.Add(6, 0);   // refs in place 0 -> 0
  gt.Add(6, 1);
  gt.Add(7, 1);   // places 0, 0, 1 -> 0
  gt.Add(7, 2);
  gt.Add(7, 3);
  gt.Add(8, 2);   // places 0, 1: tie -> the lower, 0
  gt.Add(8, 3);
  gt.Add(9, 4);   // place 1
  gt.Add(9, 5);
  gt.Add(11, 7);  // a reference outside the training frames only: left out
  std::vector<LabelledFrame> train, test;
  REQUIRE(LabelsFromGroundTruth(gt, 6, 3, &train, &test).ok());
  CHECK(Places(train) == std::vector<std::string>{"0", "0", "0", "1", "1", "1"});
  REQUIRE(test.size() == 4);
  CHECK(test[0].frame == 6);
  CHECK(test[3].frame == 9);
  CHECK(Places(test) == std::vector<std::string>{"0", "0", "0", "1"});
  // 7 frames of 3: the lone 7th frame joins place 1; 8 frames: place 2.
  REQUIRE(LabelsFromGroundTruth(gt, 7, 3, &train, &test).ok());
  CHECK(train.back().place == "1");
  REQUIRE(LabelsFromGroundTruth(gt, 8, 3, &train, &test).ok());
  CHECK(train.back().place == "2");
  CHECK(train[6].place == "2");
  CHECK_FALSE(LabelsFromGroundTruth(gt, 6, 1, &train, &test).ok());
}

TEST_CASE("robot steps: runs of one place cut into n, a lone remainder joins") {
  std::vector<LabelledFrame> l;
  for (int f = 10; f <= 16; ++f) l.push_back({f, "A"});  // 7 frames
  l.push_back({17, "B"});
  l.push_back({18, "B"});
  l.push_back({20, "B"});  // a gap starts a new run
  l.push_back({21, "B"});
  l.push_back({30, "C"});  // a run of one: a step of one
  const auto steps = CutSteps(l, 3);
  REQUIRE(steps.size() == 5);
  CHECK(steps[0] == std::vector<int>{0, 1, 2});
  CHECK(steps[1] == std::vector<int>{3, 4, 5, 6});
  CHECK(steps[2] == std::vector<int>{7, 8});
  CHECK(steps[3] == std::vector<int>{9, 10});
  CHECK(steps[4] == std::vector<int>{11});
}

TEST_CASE("labels CSV: header, comments, errors") {
  const char* path = "test_place_labels.csv";
  std::FILE* f = std::fopen(path, "w");
  REQUIRE(f != nullptr);
  std::fputs("# comment\nframe,place\n0,hall\n2,hall # trailing\n\n5,room\n", f);
  std::fclose(f);
  std::vector<LabelledFrame> l;
  REQUIRE(LoadLabels(path, &l).ok());
  REQUIRE(l.size() == 3);
  CHECK(l[1].frame == 2);
  CHECK(l[1].place == "hall");
  CHECK(l[2].place == "room");
  f = std::fopen(path, "w");
  std::fputs("3,a\n2,b\n", f);
  std::fclose(f);
  CHECK(LoadLabels(path, &l).code() == StatusCode::kDataLoss);  // decreasing
  f = std::fopen(path, "w");
  std::fputs("x,a\n", f);
  std::fclose(f);
  CHECK(LoadLabels(path, &l).code() == StatusCode::kDataLoss);
  std::remove(path);
  CHECK(LoadLabels(path, &l).code() == StatusCode::kNotFound);
}

}  // namespace
}  // namespace pirfnav

# Sourced by the CLI tests that compare two runs of pirfnav-run frame by
# frame (persist/resume_cli.sh, e2e/kidnap_cli.sh). decisions FILE prints
# every column of its per-frame CSV but the timing ones, selected by header
# name, so an added column is compared from the day it exists. A column
# that is in neither list fails the test: a new column must be named here,
# as compared or as timing, before any comparison can pass.
PIRFNAV_TIMING_COLUMNS="decode_ms features_ms sequential_ms pirf_ms step1_ms steps24_ms geometry_ms"
PIRFNAV_COMPARED_COLUMNS="frame match candidate score decision reason store matched_location
  candidate_location n_keypoints n_seq_matches n_pirf window n_candidates n_locations
  n_stored_pirfs s_best s_virtual m_best tau2_margin verified geom_locations correspondences
  inliers model geom_reason share raw_query zoom zoom_spread on_track shift fit_keypoints
  set_keypoints model_00 model_01 model_02 model_10 model_11 model_12 model_20 model_21
  model_22 coverage steps_reason model_frame held_keypoints
  zoom_bracket"

decisions() {
  awk -F, -v timing="$PIRFNAV_TIMING_COLUMNS" -v compared="$PIRFNAV_COMPARED_COLUMNS" '
    BEGIN {
      n = split(timing, t, /[ \n]+/); for (i = 1; i <= n; ++i) is_timing[t[i]] = 1
      n = split(compared, c, /[ \n]+/); for (i = 1; i <= n; ++i) is_compared[c[i]] = 1
    }
    NR == 1 {
      for (i = 1; i <= NF; ++i) {
        if ($i in is_compared) keep[++k] = i
        else if (!($i in is_timing)) {
          print "csv_decisions.sh: column \"" $i "\" is neither compared nor timing" > "/dev/stderr"
          exit 3
        }
      }
      next
    }
    {
      line = $(keep[1])
      for (j = 2; j <= k; ++j) line = line "," $(keep[j])
      print line
    }' "$1"
}

# Fails (exit 1, with the reason) unless FILE's header is fully classified.
check_columns() {
  decisions "$1" > /dev/null || { echo "FAIL: $1: unclassified CSV column" >&2; exit 1; }
}

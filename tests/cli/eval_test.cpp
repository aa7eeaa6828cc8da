// `stereomap eval` end to end: simulates a short corridor, maps it with `run`, and checks what
// `eval` prints (every JSON key, values in range, the figures measured in docs/accuracy.md,
// "Maps") and its error lines.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace stereomap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string quoted(const std::string& s) {
  std::string q;
  q += '\'';
  q += s;
  q += '\'';
  return q;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class EvalCli : public ::testing::Test {
 protected:
  // One simulated corridor and one run for the whole suite: they take a few seconds.
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / "stereomap_eval_cli_test");
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const CliRun sim =
        cli("simulate --scene corridor -o " + quoted(data().string()) + " --frames 60");
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const CliRun run =
        cli("run " + quoted(data().string()) + " -o " + quoted(out().string()) + " -q");
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static fs::path data() { return *dir_ / "D"; }
  static fs::path out() { return *dir_ / "R"; }

  static CliRun cli(const std::string& args) {
    const std::string o = (*dir_ / "stdout").string(), e = (*dir_ / "stderr").string();
    std::string cmd = quoted(STEREOMAP_CLI);
    cmd += " ";
    cmd += args;
    cmd += " > ";
    cmd += quoted(o);
    cmd += " 2> ";
    cmd += quoted(e);
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
  }

  // A copy of the run folder to break.
  static fs::path copy_of_run(const std::string& name) {
    const fs::path p = *dir_ / name;
    fs::remove_all(p);
    fs::copy(out(), p, fs::copy_options::recursive);
    return p;
  }

  static fs::path* dir_;
};

fs::path* EvalCli::dir_ = nullptr;

void expect_rate(const json& j, const char* key) {
  ASSERT_TRUE(j.contains(key)) << key;
  ASSERT_TRUE(j[key].is_number()) << key << " = " << j[key];
  EXPECT_GE(j[key].get<double>(), 0.0) << key;
  EXPECT_LE(j[key].get<double>(), 1.0) << key;
}

long count_of(const json& j, const char* key) {
  EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j[key].is_number_integer()) << key;
  const long v = j[key].get<long>();
  EXPECT_GE(v, 0) << key;
  return v;
}

void check_score(const json& s, long occupied, long visible) {
  for (const char* k : {"precision", "recall", "f1"}) expect_rate(s, k);
  EXPECT_LE(count_of(s, "correct_detections"), occupied);
  EXPECT_LE(count_of(s, "recalled_truth"), visible);
  EXPECT_NEAR(
      s["precision"].get<double>(),
      static_cast<double>(s["correct_detections"].get<long>()) / static_cast<double>(occupied),
      1e-12);
}

void check_map(const json& m, const std::string& key, const json& truth) {
  SCOPED_TRACE(key);
  for (const char* k : {"file", "content"}) {
    ASSERT_TRUE(m.contains(k) && m[k].is_string()) << k;
  }
  EXPECT_EQ(fs::path(m["file"].get<std::string>()).filename(), key + ".pgm");
  const long occupied = count_of(m, "occupied_cells");
  ASSERT_GT(occupied, 0);
  const long visible = truth["visible_occupied_cells"].get<long>();
  check_score(m["exact"], occupied, visible);
  check_score(m["within_one_cell"], occupied, visible);
  for (const char* k : {"precision", "recall", "f1"}) {
    EXPECT_GE(m["within_one_cell"][k].get<double>(), m["exact"][k].get<double>()) << k;
  }
  const json& d = m["distance_mm"];
  for (const char* k : {"mean", "p95", "max"}) {
    ASSERT_TRUE(d.contains(k) && d[k].is_number()) << k;
    EXPECT_GE(d[k].get<double>(), 0.0) << k;
  }
  EXPECT_LE(d["mean"].get<double>(), d["max"].get<double>());
  EXPECT_LE(d["p95"].get<double>(), d["max"].get<double>());
  const json& fp = m["false_positives"];
  const long total = count_of(fp, "total");
  EXPECT_EQ(total, occupied - m["exact"]["correct_detections"].get<long>());
  EXPECT_EQ(count_of(fp, "free_floor_band") + count_of(fp, "free_near_obstacle") +
                count_of(fp, "outside_near_obstacle") + count_of(fp, "outside_far"),
            total);
  if (key == "detections") {
    EXPECT_TRUE(m["free_space"].is_null());  // detections carry no free cells
  } else {
    const json& f = m["free_space"];
    ASSERT_TRUE(f.is_object());
    const long run_free = count_of(f, "run_free_cells");
    EXPECT_EQ(count_of(f, "true_free_cells"), truth["free_cells"].get<long>());
    EXPECT_LE(count_of(f, "both"), run_free);
    EXPECT_LE(count_of(f, "on_obstacles"), run_free);
    expect_rate(f, "iou");
    expect_rate(f, "precision");
  }
  const json& doors = m["doorways"];
  const long total_doors = count_of(doors, "total");
  EXPECT_EQ(total_doors, 2);  // the corridor's two doorways
  EXPECT_LE(count_of(doors, "open"), count_of(doors, "evaluated"));
  EXPECT_EQ(doors["evaluated"].get<long>() + count_of(doors, "unseen"), total_doors);
  ASSERT_EQ(static_cast<long>(doors["each"].size()), total_doors);
  for (const json& e : doors["each"]) {
    for (const char* k : {"x0_mm", "y0_mm", "x1_mm", "y1_mm"}) EXPECT_TRUE(e[k].is_number()) << k;
    count_of(e, "wall");
    const long cells = count_of(e, "cells");
    EXPECT_GT(cells, 0);  // 915 mm openings, 100 mm cells
    EXPECT_LE(count_of(e, "occupied_cells") + count_of(e, "free_cells"), cells);
    const long seen = count_of(e, "seen_cells");
    EXPECT_LE(seen, cells);
    const std::string state = e["state"].get<std::string>();
    EXPECT_TRUE(seen > 0 ? state == "open" || state == "closed" : state == "unseen") << state;
  }
}

TEST_F(EvalCli, JsonHasEveryKeyWithValuesInRange) {
  const CliRun r =
      cli("eval " + quoted(out().string()) + " --gt " + quoted(data().string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const json j = json::parse(r.out);
  EXPECT_EQ(j["run"], out().string());
  EXPECT_EQ(j["ground_truth"], (data() / "gt").string());
  EXPECT_EQ(j["resolution_mm"], 100.0);
  const json& truth = j["truth"];
  EXPECT_GT(count_of(truth, "occupied_cells"), 0);
  EXPECT_GT(count_of(truth, "visible_occupied_cells"), 0);
  EXPECT_LE(truth["visible_occupied_cells"].get<long>(), truth["occupied_cells"].get<long>());
  EXPECT_GT(count_of(truth, "free_cells"), 0);
  EXPECT_EQ(truth["doorways"], 2);
  ASSERT_EQ(j["maps"].size(), 3u);  // the simulated corridor has sonar
  for (const char* key : {"map", "detections", "sonar"}) {
    ASSERT_TRUE(j["maps"].contains(key)) << key;
    check_map(j["maps"][key], key, truth);
  }
  for (const char* key : {"map", "detections"}) {
    SCOPED_TRACE(key);
    const json& rate = j["detection_rate"][key];
    const long sonar = count_of(rate, "sonar_cells");
    EXPECT_EQ(sonar, j["maps"]["sonar"]["occupied_cells"].get<long>());
    EXPECT_LE(count_of(rate, "marked_exact"), count_of(rate, "marked_within_one_cell"));
    EXPECT_LE(rate["marked_within_one_cell"].get<long>(), sonar);
    expect_rate(rate, "exact");
    expect_rate(rate, "within_one_cell");
  }
  // Measured on this run with the default preset (sgm; docs/accuracy.md, "Maps": F1 within
  // one cell 1.000, detection rate 17.3 %; the camera sees one wall, the sonar both; with bt it
  // was 0.828 and 16.5 %): a drop of a few points in what the default preset maps fails here.
  EXPECT_GE(j["maps"]["map"]["within_one_cell"]["f1"].get<double>(), 0.95);
  EXPECT_GE(j["detection_rate"]["map"]["within_one_cell"].get<double>(), 0.15);
}

TEST_F(EvalCli, TableNamesEveryMapAndTheGroundTruthDefaultsToTheRunsCopy) {
  const CliRun r = cli("eval " + quoted(out().string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* text : {"map.pgm", "detections.pgm", "sonar.pgm", "(overlay)", "F1, exact",
                           "free-space IoU", "doorways open", "detection rate vs sonar, exact"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << " in\n" << r.out;
  }
  EXPECT_NE(r.out.find("ground truth in " + (out() / "gt").string()), std::string::npos) << r.out;
}

TEST_F(EvalCli, ErrorsAreOneLineNamingTheFile) {
  const fs::path no_det = copy_of_run("no_detections");
  fs::remove(no_det / "detections.yaml");
  CliRun r = cli("eval " + quoted(no_det.string()) + " --gt " + quoted(data().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap eval: " + (no_det / "detections.yaml").string() + ": no such file\n");
  EXPECT_EQ(r.out, "");

  const fs::path fine = copy_of_run("fine");
  std::string yaml = slurp(fine / "map.yaml");
  const auto at = yaml.find("resolution: 0.1");
  ASSERT_NE(at, std::string::npos) << yaml;
  yaml.replace(at, 15, "resolution: 0.05");
  std::ofstream(fine / "map.yaml") << yaml;
  r = cli("eval " + quoted(fine.string()) + " --gt " + quoted(data().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap eval: " + (fine / "map.yaml").string() +
                       ": resolution 50 mm differs from 100 mm of " +
                       (data() / "gt" / "map.yaml").string() +
                       ": maps of different resolutions cannot be compared\n");

  r = cli("eval " + quoted(out().string()) + " --gt " + quoted((*dir_ / "nowhere").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap eval: " + (*dir_ / "nowhere").string() + ": no such folder\n");

  const fs::path no_gt = copy_of_run("no_gt");
  fs::remove_all(no_gt / "gt");
  r = cli("eval " + quoted(no_gt.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap eval: --gt is required: " + (no_gt / "gt" / "map.yaml").string() +
                       " does not exist\n");

  const fs::path bad_doors = copy_of_run("bad_doors");
  std::ofstream(bad_doors / "gt" / "doorways.csv") << "wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,1,2\n";
  r = cli("eval " + quoted(bad_doors.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap eval: " + (bad_doors / "gt" / "doorways.csv").string() +
                       ":2: has 3 fields, the header has 5\n");
}

}  // namespace
}  // namespace stereomap

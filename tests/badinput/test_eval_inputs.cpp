// nb_eval on bad input: implausible poses refused on read with file:line and frame, no non-finite
// figure ever written, folders where files are expected, outputs that would destroy inputs or devices.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "badinput/fixtures.h"
#include "support/test_data.h"

namespace nb::test {
namespace {
namespace fs = std::filesystem;

// A directory with gt.txt (40 frames) and est.txt, whose line `line` (1-based) is replaced by `bad`.
struct EvalCase {
  std::string dir, gt, est;
  EvalCase(const std::string& name, int line = 0, const std::string& bad = "") : dir(temp_dir("badinput_" + name)) {
    gt = dir + "/gt.txt", est = dir + "/est.txt";
    write_text(gt, kitti_trajectory(40));
    std::istringstream in(kitti_trajectory(40));
    std::string text;
    int n = 0;
    for (std::string l; std::getline(in, l);) text += (++n == line ? bad : l) + "\n";
    write_text(est, text);
  }
  CommandResult eval(const std::string& args) const {
    return run_command(app("nb/nb_eval") + " --gt " + gt + " --est " + est + " " + args);
  }
};

TEST(BadInputEval, HugeTranslationIsRefusedNamingLineAndFrame) {
  const EvalCase c("eval_huge", 5, "1 0 0 1e300 0 1 0 0 0 0 1 4");
  const CommandResult r = c.eval("--json " + c.dir + "/m.json");
  EXPECT_TRUE(exits_with(r, 1, "est.txt:5: frame 4: translation 1e+300 m is beyond 1e+09 m"));
  EXPECT_FALSE(fs::exists(c.dir + "/m.json"));
}

TEST(BadInputEval, NonOrthonormalAndSingularRotationsAreRefused) {
  EXPECT_TRUE(exits_with(EvalCase("eval_scaled", 3, "2 0 0 0 0 1 0 0 0 0 1 2").eval(""), 1,
                         "est.txt:3: frame 2: rotation is not orthonormal"));
  EXPECT_TRUE(exits_with(EvalCase("eval_singular", 7, "0 0 0 0 0 0 0 0 0 0 0 6").eval(""), 1,
                         "est.txt:7: frame 6: rotation is not orthonormal"));
  EXPECT_TRUE(exits_with(EvalCase("eval_mirror", 2, "-1 0 0 0 0 1 0 0 0 0 1 1").eval(""), 1,
                         "est.txt:2: frame 1: rotation is a reflection"));
  EXPECT_TRUE(exits_with(EvalCase("eval_nan", 4, "1 0 0 nan 0 1 0 0 0 0 1 3").eval(""), 1,
                         "est.txt:4: not a finite number: 'nan'"));
}

TEST(BadInputEval, DegenerateAlignmentWritesNoNonFiniteFigure) {
  // An estimate that never moves: its 7-DoF (Umeyama) scale is 0/0.
  const std::string dir = temp_dir("badinput_eval_still");
  write_text(dir + "/gt.txt", kitti_trajectory(300));
  std::string still;
  for (int f = 0; f < 300; ++f) still += "1 0 0 0 0 1 0 0 0 0 1 0\n";
  write_text(dir + "/est.txt", still);
  const std::string eval = app("nb/nb_eval") + " --gt " + dir + "/gt.txt --est " + dir + "/est.txt --json " + dir;
  EXPECT_TRUE(
      exits_with(run_command(eval + "/m.json --align 7dof"), 1, "est.txt vs " + dir + "/gt.txt: t_err_pct came out"));
  EXPECT_FALSE(fs::exists(dir + "/m.json"));
  // Too short for any 100 m segment: the segment errors are undefined and written as null, not refused.
  write_text(dir + "/short.txt", kitti_trajectory(20));
  const CommandResult r = run_command(app("nb/nb_eval") + " --gt " + dir + "/gt.txt --est " + dir +
                                      "/short.txt --json " + dir + "/short.json");
  EXPECT_TRUE(exits_with(r, 0, "short"));
  const auto json = nlohmann::json::parse(read_text(dir + "/short.json"));
  EXPECT_TRUE(json.at("t_err_pct").is_null()) << json;
  EXPECT_TRUE(json.at("r_err_deg_per_100m").is_null()) << json;
  EXPECT_EQ(json.at("segments"), 0) << json;
}

TEST(BadInputEval, BatchMeansLeaveOutUndefinedSegmentErrors) {
  const std::string dir = temp_dir("badinput_eval_batch");
  std::string still;
  for (int f = 0; f < 300; ++f) still += "1 0 0 0 0 1 0 0 0 0 1 0\n";
  for (const char* seq : {"01", "02"}) write_text(dir + "/gt/" + seq + ".txt", kitti_trajectory(300));
  write_text(dir + "/est/01.txt", still);                 // never moves: t_err ~100 %
  write_text(dir + "/est/02.txt", kitti_trajectory(20));  // no 100 m segment: t_err undefined
  const CommandResult r =
      run_command(app("nb/nb_eval") + " --gt-dir " + dir + "/gt --est-dir " + dir + "/est --json " + dir + "/all.json");
  ASSERT_TRUE(exits_with(r, 0, "02"));
  const auto json = nlohmann::json::parse(read_text(dir + "/all.json"));
  const double top = json.at("t_err_pct");
  EXPECT_EQ(top, json.at("sequences").at("01").at("t_err_pct").get<double>()) << json;
  EXPECT_TRUE(json.at("sequences").at("02").at("t_err_pct").is_null()) << json;
  EXPECT_GT(top, 50) << json;
}

TEST(BadInputEval, AFolderWhereAFileIsExpectedIsNamed) {
  const EvalCase c("eval_folder");
  EXPECT_TRUE(exits_with(run_command(app("nb/nb_eval") + " --gt " + c.dir + " --est " + c.est), 1,
                         c.dir + ": is a folder, expected a file"));
  EXPECT_TRUE(exits_with(c.eval("--json " + c.dir), 1, "--json " + c.dir + ": is a folder"));
}

TEST(BadInputEval, OutputsNeverOverwriteInputsOrEachOther) {
  const EvalCase c("eval_same");
  const std::string before = read_text(c.est);
  EXPECT_TRUE(exits_with(c.eval("--json " + c.est), 1, "--json " + c.est + " is also the input --est"));
  fs::create_symlink(c.est, c.dir + "/link.json");  // the same file under another name
  EXPECT_TRUE(exits_with(c.eval("--json " + c.dir + "/link.json"), 1, "is also the input --est"));
  EXPECT_EQ(read_text(c.est), before);
  EXPECT_TRUE(
      exits_with(c.eval("--plot " + c.dir + " --json " + c.dir + "/est_top.png"), 1, "--json and --plot both name"));
}

TEST(BadInputEval, DevicesAreWrittenThroughNotReplaced) {
  const EvalCase c("eval_device");
  // Through a link, so that a regression replaces the link and not the machine's /dev/full.
  fs::create_symlink("/dev/full", c.dir + "/full.json");
  EXPECT_TRUE(exits_with(c.eval("--json " + c.dir + "/full.json"), 1, "No space left on device"));
  EXPECT_TRUE(fs::is_symlink(c.dir + "/full.json"));
  EXPECT_TRUE(fs::is_character_file("/dev/full"));

  const std::string fifo = c.dir + "/pipe.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    received = read_text(fifo);
    done = true;
  });
  const CommandResult r = c.eval("--json " + fifo);
  while (!done) {  // a writer that opens and closes unblocks the reader if the app never opened the pipe
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  reader.join();
  EXPECT_TRUE(exits_with(r, 0, "t_err"));
  EXPECT_TRUE(nlohmann::json::parse(received).at("ate_m").is_number()) << received;
  EXPECT_TRUE(fs::is_fifo(fifo));
}

TEST(BadInputEval, AnOutputThroughASymlinkReplacesTheFileAndKeepsTheLink) {
  const EvalCase c("eval_symlink");
  write_text(c.dir + "/real/m.json", "old");
  fs::create_symlink(c.dir + "/real/m.json", c.dir + "/m.json");
  EXPECT_TRUE(exits_with(c.eval("--json " + c.dir + "/m.json"), 0, "t_err"));
  EXPECT_TRUE(fs::is_symlink(c.dir + "/m.json"));
  EXPECT_TRUE(nlohmann::json::parse(read_text(c.dir + "/real/m.json")).at("ate_m").is_number());
}

TEST(BadInputEval, AnOutputFolderBlockedByAFileIsNamed) {
  const EvalCase c("eval_blocked");
  EXPECT_TRUE(exits_with(c.eval("--json " + c.gt + "/sub/m.json"), 1, c.gt + " is not a folder"));
  EXPECT_TRUE(exits_with(c.eval("--plot " + c.gt + "/plots"), 1, c.gt + " is not a folder"));
}

}  // namespace
}  // namespace nb::test

namespace nb::test {
namespace {

// nb_plot_log: a log's curves as two PNGs; a malformed line is named with its file and line, and nothing is
// written; the log itself is never an output.
TEST(BadInputPlotLog, CurvesAreWrittenAndAMalformedLineIsNamed) {
  const std::string dir = temp_dir("plot_log"), log = dir + "/log.jsonl";
  write_text(log, R"({"type":"train","step":10,"loss":0.5,"temporal":0.4,"stereo":0.1}
{"type":"train","step":20,"loss":0.4,"temporal":0.3,"stereo":0.1}
{"type":"val","step":20,"sequence":"10","refined":false,"t_err_pct":30.5}
{"type":"select","step":20}
)");
  const std::string plot = app("nb/nb_plot_log") + " --log " + log + " --out " + dir;
  const CommandResult ok = run_command(plot + "/plots");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_GT(fs::file_size(dir + "/plots/loss.png"), 1000u);
  EXPECT_GT(fs::file_size(dir + "/plots/val_t_err.png"), 1000u);
  write_text(log, read_text(log) + "{\"type\":\"train\",\"step\":\"thirty\"}\n");
  EXPECT_TRUE(exits_with(run_command(plot + "/bad"), 1, log + ":5: a train line without a numeric step"));
  write_text(log, "not json\n");
  EXPECT_TRUE(exits_with(run_command(plot + "/bad"), 1, log + ":1: not a JSON object"));
  EXPECT_FALSE(fs::exists(dir + "/bad/loss.png"));
}

}  // namespace
}  // namespace nb::test

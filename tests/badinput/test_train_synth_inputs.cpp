// nb_train, nb_prepare and nb_synth on bad input, round two: a --set without a value, a negative world size,
// a config that the run would overwrite (out_dir holding it), outputs that are links to inputs, a sequence
// name that leaves --out, frame counts out of range; each refused by name before any work, the inputs
// unchanged.
#include <filesystem>

#include "badinput/fixtures.h"
#include "support/test_data.h"

namespace nb::test {
namespace {
namespace fs = std::filesystem;

constexpr int kCliValidationError = 105;  // CLI11's exit code for a value its check refuses

std::string tiny_config() { return std::string(NB_SOURCE_DIR) + "/configs/tiny.yaml"; }

TEST(BadInputTrain, ASetWithoutAValueIsRefused) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  const std::string dir = temp_dir("badinput_train_set_empty");
  const CommandResult r = run_command(app("train/nb_train") + " " + tiny_config() +
                                      " --threads 1 --set optim.lr= --set out_dir=" + dir + "/run");
  EXPECT_TRUE(exits_with(r, 1, "--set optim.lr: no value"));
  EXPECT_FALSE(fs::exists(dir + "/run"));
}

TEST(BadInputTrain, ANegativeWorldSizeIsRefused) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  const CommandResult r = run_command(app("train/nb_train") + " " + tiny_config() + " --threads 1 --world-size -3");
  EXPECT_TRUE(exits_with(r, kCliValidationError, "--world-size"));
}

TEST(BadInputTrain, AConfigInsideItsOwnOutDirIsNotOverwritten) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  const std::string dir = temp_dir("badinput_train_own_config"), config = dir + "/config.yaml";
  const std::string text = "base: " + tiny_config() + "\nout_dir: " + dir + "\n";
  write_text(config, text);
  const CommandResult r = run_command(app("train/nb_train") + " " + config + " --threads 1");
  EXPECT_TRUE(exits_with(r, 1, "which this run writes"));
  EXPECT_EQ(read_text(config), text);
}

// A validation sequence missing a frame or its ground truth is refused before the first step (it used to
// fail after all of them, without a final checkpoint).
TEST(BadInputTrain, AValidationSequenceMissingAFrameOrPosesIsRefusedBeforeTraining) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  const std::string dir = temp_dir("badinput_train_val_sequence"), data = dir + "/data";
  ASSERT_EQ(
      run_command(app("nb/nb_synth") + " --out " + data + " --seq 00 --frames 40 --seed 1 --width 128 --height 64")
          .exit_code,
      0);
  fs::copy(data + "/sequences/00", data + "/sequences/01", fs::copy_options::recursive);
  fs::copy_file(data + "/poses/00.txt", data + "/poses/01.txt");
  fs::remove(data + "/sequences/01/image_2/000017.png");
  const std::string train = app("train/nb_train") + " " + tiny_config() + " --threads 1 --set data.root=" + data +
                            " --set 'data.val_sequences=[\"01\"]' --set optim.max_steps=100000 --set out_dir=" + dir +
                            "/run";
  EXPECT_TRUE(
      exits_with(run_command(train), 1,
                 data + "/sequences/01/image_2/000017.png: image not found (frame 17 of validation sequence 01)"));
  EXPECT_FALSE(fs::exists(dir + "/run/checkpoint.pt"));
  fs::copy_file(data + "/sequences/00/image_2/000017.png", data + "/sequences/01/image_2/000017.png");
  fs::remove(data + "/poses/01.txt");
  EXPECT_TRUE(exits_with(run_command(train), 1, "sequences/01: no ground truth (poses/01.txt beside sequences/)"));
  EXPECT_FALSE(fs::exists(dir + "/run/checkpoint.pt"));
}

// out_dir/log.jsonl linked to the ground truth: the run appends to its log, so it would write onto the poses.
TEST(BadInputTrain, ALinkedFileInOutDirIsRefused) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  const std::string dir = temp_dir("badinput_train_linked_log"), data = dir + "/data", run = dir + "/run";
  ASSERT_EQ(
      run_command(app("nb/nb_synth") + " --out " + data + " --seq 00 --frames 20 --seed 1 --width 128 --height 64")
          .exit_code,
      0);
  const std::string poses = data + "/poses/00.txt", before = read_text(poses);
  fs::create_directories(run);
  fs::create_symlink(poses, run + "/log.jsonl");
  const CommandResult r =
      run_command(app("train/nb_train") + " " + tiny_config() + " --threads 1 --set data.root=" + data +
                  " --set optim.max_steps=2 --set out_dir=" + run);
  EXPECT_TRUE(exits_with(r, 1, "out_dir " + run + "/log.jsonl: a link (to " + poses + ")"));
  EXPECT_EQ(read_text(poses), before);
  EXPECT_FALSE(fs::exists(run + "/checkpoint.pt"));
}

// A cache folder that is a linked copy of the source (cp -rs): calib.txt was rescaled through its link.
TEST(BadInputPrepare, ALinkedCopyOfTheSourceIsRefused) {
  const std::string dir = temp_dir("badinput_prepare_linked_copy"), data = make_dataset(dir, 4);
  const std::string calib = data + "/sequences/00/calib.txt", before = read_text(calib);
  ASSERT_EQ(run_command("cp -rs " + data + " " + dir + "/cache").exit_code, 0);
  const CommandResult r =
      run_command(app("nb/nb_prepare") + " --data " + data + " --out " + dir + "/cache --width 32 --height 32 --quiet");
  EXPECT_TRUE(exits_with(r, 1, ": a link (to " + data + "/"));
  EXPECT_EQ(read_text(calib), before);
}

TEST(BadInputSynth, ASequenceNameThatLeavesOutIsRefused) {
  const std::string dir = temp_dir("badinput_synth_escape");
  const CommandResult r =
      run_command(app("nb/nb_synth") + " --threads 1 --out " + dir + "/data --seq ../../escape --frames 3");
  EXPECT_TRUE(exits_with(r, kCliValidationError, "is not a sequence name"));
  EXPECT_FALSE(fs::exists(dir + "/escape"));
  EXPECT_FALSE(fs::exists(dir + "/data"));
}

TEST(BadInputSynth, FrameCountsOutOfRangeAreRefused) {
  const std::string dir = temp_dir("badinput_synth_frames");
  for (const char* frames : {"0", "2000000000"}) {
    const CommandResult r = run_command(app("nb/nb_synth") + " --threads 1 --out " + dir + "/data --frames " + frames);
    EXPECT_TRUE(exits_with(r, kCliValidationError, "200000")) << frames;
  }
  EXPECT_FALSE(fs::exists(dir + "/data"));
}

}  // namespace
}  // namespace nb::test

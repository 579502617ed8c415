// nb_loops and nb_vocab on bad input: corrupt vocabulary headers, bad calibration (NaN, singular P2,
// non-positive focal length), --set on an empty config, folders for files, outputs onto inputs, a times.txt
// shorter than the images.
#include <filesystem>

#include "badinput/fixtures.h"
#include "support/test_data.h"

namespace nb::test {
namespace {
namespace fs = std::filesystem;

// A dataset of 10 frames (with `calib`) and a valid binary vocabulary in a fresh folder.
struct PlaceCase {
  std::string dir, data, vocab;
  explicit PlaceCase(const std::string& name, const std::string& calib = kKittiCalib)
      : dir(temp_dir("badinput_" + name)) {
    data = make_dataset(dir, 10, calib);
    vocab = dir + "/vocab.bin";
    write_small_vocabulary(vocab);
  }
  CommandResult loops(const std::string& args, const std::string& vocab_path = "") const {
    return run_command(app("backend/nb_loops") + " --quiet --threads 1 --sequence " + data + "/sequences/00 --vocab " +
                       (vocab_path.empty() ? vocab : vocab_path) + " " + args);
  }
  // A copy of the vocabulary with the 4 bytes at `offset` set to 0xFF (the header: k at 8, L at 12, nodes at 24).
  std::string corrupted(size_t offset, size_t bytes = 4) const {
    std::string b = read_text(vocab);
    for (size_t i = 0; i < bytes; ++i) b[offset + i] = '\xFF';
    const std::string path = dir + "/corrupt_" + std::to_string(offset) + ".bin";
    write_text(path, b);
    return path;
  }
};

TEST(BadInputPlace, TheSequenceRunsAsGiven) {  // the baseline the other cases break
  const PlaceCase c("place_ok");
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/loops.txt"), 0, "10 frames"));
}

// Without ground truth nothing else counts the frames: a times.txt shorter than the images would cut the run.
TEST(BadInputPlace, ATimesFileShorterThanTheImagesIsNamed) {
  const PlaceCase c("times_short");
  const std::string times = c.data + "/sequences/00/times.txt";
  std::string text = read_text(times);
  for (int k = 0; k < 5; ++k) text.erase(text.find_last_of('\n', text.size() - 2) + 1);
  write_text(times, text);
  fs::remove(c.data + "/poses/00.txt");
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/loops.txt"), 1, times + ": 5 timestamps, but "));
  EXPECT_EQ(read_text(times), text);
}

TEST(BadInputPlace, CorruptVocabularyHeadersAreRefusedWithThePath) {
  const PlaceCase c("place_vocab");
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt", c.corrupted(8, 1)), 1,
                         "corrupt_8.bin: corrupt vocabulary header: k 255"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt", c.corrupted(12)), 1,
                         "corrupt_12.bin: corrupt vocabulary header: k 3, L 4294967295"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt", c.corrupted(24, 1)), 1,
                         "corrupt_24.bin: corrupt vocabulary header:"));
  std::string cut = read_text(c.vocab);
  write_text(c.dir + "/cut.bin", cut.substr(0, cut.size() - 3));
  EXPECT_TRUE(
      exits_with(c.loops("--out " + c.dir + "/l.txt", c.dir + "/cut.bin"), 1, "cut.bin: vocabulary file is truncated"));
  write_text(c.dir + "/long.bin", cut + "x");
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt", c.dir + "/long.bin"), 1, "longer than its header says"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt", c.dir), 1, c.dir + ": is a folder, expected a file"));
}

TEST(BadInputPlace, BadCalibrationIsRefusedWithFileAndLine) {
  std::string calib = kKittiCalib;
  const auto line = [&](int i) {  // P<i>'s line of the real calib, 0-based
    std::istringstream in(calib);
    std::string l;
    for (int k = 0; k <= i; ++k) std::getline(in, l);
    return l;
  };
  const auto replaced = [&](int i, const std::string& from, const std::string& to) {
    std::string text = calib;
    const std::string l = line(i);
    std::string bad = l;
    bad.replace(bad.find(from), from.size(), to);
    text.replace(text.find(l), l.size(), bad);
    return text;
  };
  const std::string fx = "7.188560000000e+02";
  const struct {
    std::string name, calib, message;
  } cases[] = {
      {"nan", replaced(2, fx, "nan"), "calib.txt:3: not a finite number: 'nan'"},
      {"singular", replaced(2, "1.000000000000e+00", "0"),
       "calib.txt:3: P2: the left 3x3 block must be K = [fx 0 cx; 0 fy cy; 0 0 1]"},
      {"focal", replaced(2, fx, "-7"), "calib.txt:3: P2: focal lengths fx = -7"},
      {"twice", calib + line(2) + "\n", "calib.txt:5: P2: given twice (first on line 3)"},
  };
  for (const auto& bad : cases) {
    const PlaceCase c("place_calib_" + bad.name, bad.calib);
    EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt"), 1, bad.message)) << bad.name;
  }
}

TEST(BadInputPlace, SetOnAnEmptyConfigNamesTheKey) {
  const PlaceCase c("place_config");
  write_text(c.dir + "/empty.yaml", "");
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt --config " + c.dir + "/empty.yaml --set min_consecutive=3"),
                         1, "--set min_consecutive: unknown key 'min_consecutive' (the config is empty)"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/l.txt --config " + c.dir), 1, c.dir + ": is a folder"));
}

TEST(BadInputPlace, OutputsNeverOverwriteInputs) {
  const PlaceCase c("place_outputs");
  const std::string vocab_before = read_text(c.vocab), image = c.data + "/sequences/00/image_2/000003.png";
  EXPECT_TRUE(exits_with(c.loops("--out " + c.vocab), 1, "--out " + c.vocab + " is also the input --vocab"));
  EXPECT_TRUE(exits_with(c.loops("--out " + image), 1, "is also the input an image of --sequence"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.dir + "/x.txt --decisions " + c.dir + "/x.txt"), 1,
                         "--out and --decisions both name"));
  EXPECT_TRUE(exits_with(c.loops("--out " + c.vocab + "/x.txt"), 1, c.vocab + " is not a folder"));
  EXPECT_EQ(read_text(c.vocab), vocab_before);

  const std::string image_before = read_text(image);
  const CommandResult r = run_command(app("backend/nb_vocab") + " --quiet --threads 1 --k 3 --L 2 --sequences " +
                                      c.data + "/sequences/00 --stride 2 --out " + image);
  EXPECT_TRUE(exits_with(r, 1, "--out " + image + " is also the input an image of --sequences"));
  EXPECT_EQ(read_text(image), image_before);
}

}  // namespace
}  // namespace nb::test

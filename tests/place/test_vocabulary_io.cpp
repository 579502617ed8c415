// Vocabulary files: the DBoW2 / ORB-SLAM2 text reader on a real vocabulary file (shared data), round trips
// through both formats, and errors that name the file and line.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "backend/place_recognition/vocabulary_io.h"
#include "nb/base/error.h"
#include "support/test_data.h"

namespace nb::place {
namespace {

// The file's lines split into numbers, read here independently of the library.
std::vector<std::vector<double>> read_numbers(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> lines;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ss(line);
    std::vector<double> v;
    for (double x; ss >> x;) v.push_back(x);
    if (!v.empty()) lines.push_back(v);
  }
  return lines;
}

void expect_same_transform(const Vocabulary& a, const Vocabulary& b) {
  std::mt19937_64 rng(3);
  for (int t = 0; t < 200; ++t) {
    Descriptor d;
    for (auto& x : d.bits) x = rng();
    double wa = 0, wb = 0;
    EXPECT_EQ(a.transform(d, &wa), b.transform(d, &wb));
    EXPECT_DOUBLE_EQ(wa, wb);
  }
}

TEST(VocabularyIo, ReadsTheDbow2TextFormat) {
  NB_REQUIRE_SHARED_DATA();
  const std::string path = test::shared_data("vocab/orb_small_voc.txt");
  const Vocabulary v = load_dbow2_text(path);
  const auto lines = read_numbers(path);
  ASSERT_EQ(lines[0].size(), 4u);
  EXPECT_EQ(v.k(), static_cast<int>(lines[0][0]));
  EXPECT_EQ(v.L(), static_cast<int>(lines[0][1]));
  EXPECT_EQ(v.scoring(), Scoring::l1);
  EXPECT_EQ(v.weighting(), Weighting::tf_idf);
  EXPECT_EQ(v.num_nodes(), lines.size());  // root + one line per node
  // Words are the leaves in file order, with the file's weights and descriptors.
  WordId w = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    ASSERT_EQ(lines[i].size(), 35u);
    if (lines[i][1] != 1) continue;
    EXPECT_NEAR(v.word_weight(w), lines[i][34], 1e-12) << "line " << i + 1;
    for (int b = 0; b < 32; ++b) EXPECT_EQ(v.word_descriptor(w).byte(b), lines[i][2 + b]);
    ++w;
  }
  EXPECT_EQ(v.num_words(), w);
}

TEST(VocabularyIo, BothFormatsRoundTrip) {
  NB_REQUIRE_SHARED_DATA();
  const Vocabulary v = load_vocabulary(test::shared_data("vocab/orb_small_voc.txt"));
  const std::string dir = test::temp_dir("place_vocab_io");
  save_vocabulary(dir + "/v.bin", v);
  save_vocabulary(dir + "/v.txt", v);
  const Vocabulary bin = load_vocabulary(dir + "/v.bin"), txt = load_vocabulary(dir + "/v.txt");
  EXPECT_EQ(bin.fingerprint(), v.fingerprint());
  EXPECT_EQ(txt.fingerprint(), v.fingerprint());
  // The text written is line for line the numbers of the original file.
  const auto original = read_numbers(test::shared_data("vocab/orb_small_voc.txt")),
             written = read_numbers(dir + "/v.txt");
  ASSERT_EQ(original.size(), written.size());
  for (size_t i = 0; i < original.size(); ++i) EXPECT_EQ(original[i], written[i]) << "line " << i + 1;
  expect_same_transform(v, bin);
  expect_same_transform(v, txt);
}

TEST(VocabularyIo, MalformedFilesNameFileAndLine) {
  NB_REQUIRE_SHARED_DATA();
  const std::string dir = test::temp_dir("place_vocab_bad");
  std::ifstream in(test::shared_data("vocab/orb_small_voc.txt"));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const auto write = [&](const std::string& name, size_t bad_line, const std::string& text) {
    std::ofstream out(dir + "/" + name);
    for (size_t i = 0; i < lines.size(); ++i) out << (i + 1 == bad_line ? text : lines[i]) << '\n';
    return dir + "/" + name;
  };
  const auto message = [](const std::string& path) {
    try {
      load_vocabulary(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(write("short.txt", 7, "0 1 2 3")).find("short.txt:7:"), std::string::npos);
  EXPECT_NE(message(write("byte.txt", 9, "0 1 " + std::string(31 * 2, ' ') + "300")).find("byte.txt:9:"),
            std::string::npos);
  EXPECT_NE(message(write("header.txt", 1, "9 3 7 0")).find("header.txt:1:"), std::string::npos);
  std::string ones;  // the 32 descriptor bytes of a node line, each " 1"
  for (int k = 0; k < 32; ++k) ones += " 1";
  EXPECT_NE(message(write("parent.txt", 4, "900 1" + ones + " 0.5")).find("parent.txt:4:"), std::string::npos);
  // A truncated binary file.
  const Vocabulary v = load_vocabulary(test::shared_data("vocab/orb_small_voc.txt"));
  save_vocabulary(dir + "/v.bin", v);
  std::string bytes;
  {
    std::ifstream b(dir + "/v.bin", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(b), {});
  }
  std::ofstream(dir + "/cut.bin", std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  EXPECT_NE(message(dir + "/cut.bin").find("truncated"), std::string::npos);
}

}  // namespace
}  // namespace nb::place

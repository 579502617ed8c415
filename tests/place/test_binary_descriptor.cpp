// Hamming distance and bitwise majority of 256-bit descriptors against OpenCV's norm and per-bit counts.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/core.hpp>

#include "backend/place_recognition/binary_descriptor.h"
#include "nb/base/error.h"

namespace nb::place {
namespace {

cv::Mat random_rows(int n, uint64_t seed) {
  cv::Mat m(n, 32, CV_8U);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TEST(BinaryDescriptor, HammingMatchesOpenCvNorm) {
  const cv::Mat m = random_rows(50, 3);
  const std::vector<Descriptor> d = descriptors_from_mat(m);
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j)
      EXPECT_EQ(hamming(d[i], d[j]), static_cast<int>(cv::norm(m.row(i), m.row(j), cv::NORM_HAMMING)));
  EXPECT_EQ(cv::norm(descriptors_to_mat(d), m, cv::NORM_INF), 0.0);  // row layout round trip
}

TEST(BinaryDescriptor, BitsFollowOpenCvByteOrder) {
  cv::Mat m = cv::Mat::zeros(1, 32, CV_8U);
  m.at<uint8_t>(0, 5) = 0x81;  // bits 40 and 47
  const Descriptor d = descriptor_from_row(m, 0);
  for (int b = 0; b < 256; ++b) EXPECT_EQ(d.bit(b), b == 40 || b == 47) << b;
  EXPECT_EQ(d.byte(5), 0x81);
}

TEST(BinaryDescriptor, MajorityIsPerBitVote) {
  const std::vector<Descriptor> d = descriptors_from_mat(random_rows(7, 11));
  for (size_t n : {1u, 2u, 5u, 7u}) {
    std::vector<uint32_t> idx(n);
    for (size_t i = 0; i < n; ++i) idx[i] = static_cast<uint32_t>(i);
    const Descriptor m = majority(d, idx);
    for (int b = 0; b < 256; ++b) {
      int ones = 0;
      for (uint32_t i : idx) ones += d[i].bit(b);
      EXPECT_EQ(m.bit(b), 2 * ones >= static_cast<int>(n)) << "n=" << n << " bit " << b;
    }
  }
  EXPECT_EQ(majority(d, {}), Descriptor());
}

TEST(BinaryDescriptor, RejectsNonOrbMatrices) {
  EXPECT_THROW(descriptors_from_mat(cv::Mat::zeros(3, 16, CV_8U)), Error);
  EXPECT_THROW(descriptors_from_mat(cv::Mat::zeros(3, 32, CV_32F)), Error);
}

}  // namespace
}  // namespace nb::place

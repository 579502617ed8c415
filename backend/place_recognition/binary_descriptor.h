// 256-bit binary descriptors (ORB): Hamming distance and the bitwise majority ("mean") of a set,
// the two operations the k-majority vocabulary tree is built on.
#pragma once
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace nb::place {

struct Descriptor {
  uint64_t bits[4] = {0, 0, 0, 0};

  bool operator==(const Descriptor& o) const {
    return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2] && bits[3] == o.bits[3];
  }
  bool operator!=(const Descriptor& o) const { return !(*this == o); }
  // Bit b (0-255), counted from the least significant bit of byte 0.
  bool bit(int b) const { return (bits[b >> 6] >> (b & 63)) & 1u; }
  void set_bit(int b) { bits[b >> 6] |= uint64_t{1} << (b & 63); }
  // Byte i (0-31) in OpenCV's row layout.
  uint8_t byte(int i) const { return static_cast<uint8_t>(bits[i >> 3] >> ((i & 7) * 8)); }
  void set_byte(int i, uint8_t v);
};

inline int hamming(const Descriptor& a, const Descriptor& b) {
  return __builtin_popcountll(a.bits[0] ^ b.bits[0]) + __builtin_popcountll(a.bits[1] ^ b.bits[1]) +
         __builtin_popcountll(a.bits[2] ^ b.bits[2]) + __builtin_popcountll(a.bits[3] ^ b.bits[3]);
}

// Row r of an OpenCV CV_8U descriptor matrix with 32 columns (ORB).
Descriptor descriptor_from_row(const cv::Mat& descriptors, int r);
// All rows; nb::Error if the matrix is not CV_8U x 32.
std::vector<Descriptor> descriptors_from_mat(const cv::Mat& descriptors);
cv::Mat descriptors_to_mat(const std::vector<Descriptor>& descriptors);

// Bitwise majority of descriptors[indices]: bit set where at least half of them have it set
// (the binary centroid of k-majority clustering). Empty input gives the zero descriptor.
Descriptor majority(const std::vector<Descriptor>& descriptors, const std::vector<uint32_t>& indices);

}  // namespace nb::place

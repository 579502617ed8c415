#include "backend/place_recognition/binary_descriptor.h"

#include <cstring>

#include "nb/base/error.h"

namespace nb::place {

void Descriptor::set_byte(int i, uint8_t v) {
  const int shift = (i & 7) * 8;
  bits[i >> 3] = (bits[i >> 3] & ~(uint64_t{0xff} << shift)) | (uint64_t{v} << shift);
}

Descriptor descriptor_from_row(const cv::Mat& descriptors, int r) {
  Descriptor d;
  const uint8_t* row = descriptors.ptr<uint8_t>(r);
  for (int i = 0; i < 32; ++i) d.set_byte(i, row[i]);
  return d;
}

std::vector<Descriptor> descriptors_from_mat(const cv::Mat& descriptors) {
  if (descriptors.empty()) return {};
  if (descriptors.type() != CV_8U || descriptors.cols != 32)
    fail("binary descriptors must be CV_8U with 32 columns, got type ", descriptors.type(), " x ", descriptors.cols);
  std::vector<Descriptor> out(descriptors.rows);
  for (int r = 0; r < descriptors.rows; ++r) out[r] = descriptor_from_row(descriptors, r);
  return out;
}

cv::Mat descriptors_to_mat(const std::vector<Descriptor>& descriptors) {
  cv::Mat m(static_cast<int>(descriptors.size()), 32, CV_8U);
  for (int r = 0; r < m.rows; ++r)
    for (int i = 0; i < 32; ++i) m.at<uint8_t>(r, i) = descriptors[r].byte(i);
  return m;
}

Descriptor majority(const std::vector<Descriptor>& descriptors, const std::vector<uint32_t>& indices) {
  Descriptor out;
  if (indices.empty()) return out;
  int counts[256] = {0};
  for (uint32_t idx : indices) {
    const Descriptor& d = descriptors[idx];
    for (int w = 0; w < 4; ++w) {
      uint64_t v = d.bits[w];
      while (v) {
        counts[w * 64 + __builtin_ctzll(v)]++;
        v &= v - 1;
      }
    }
  }
  const int n = static_cast<int>(indices.size());
  for (int b = 0; b < 256; ++b)
    if (2 * counts[b] >= n) out.set_bit(b);
  return out;
}

}  // namespace nb::place

#include "backend/place_recognition/vocabulary_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"

namespace nb::place {
namespace {

constexpr char kMagic[8] = {'N', 'B', 'V', 'O', 'C', '0', '0', '1'};

std::string read_all(const std::string& path) {
  require_input_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open vocabulary file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Minimal tokenizer over a text buffer that knows the current line for messages.
class TextCursor {
 public:
  TextCursor(const std::string& path, const std::string& text)
      : path_(path), p_(text.c_str()), end_(p_ + text.size()) {}

  // Moves to the start of the next non-blank line; false at end of file.
  bool next_line() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    return p_ < end_;
  }
  long integer(const char* what) {
    skip_spaces();
    char* e = nullptr;
    errno = 0;
    const long v = std::strtol(p_, &e, 10);
    if (e == p_ || errno) error(std::string("expected an integer (") + what + ")");
    p_ = e;
    return v;
  }
  double real(const char* what) {
    skip_spaces();
    char* e = nullptr;
    const double v = std::strtod(p_, &e);
    if (e == p_) error(std::string("expected a number (") + what + ")");
    p_ = e;
    return v;
  }
  void end_of_line() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t')) ++p_;
    if (p_ < end_ && *p_ != '\n' && *p_ != '\r') error("unexpected text at the end of the line");
  }
  [[noreturn]] void error(const std::string& message) const { fail(path_, ':', line_, ": ", message); }

 private:
  void skip_spaces() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t')) ++p_;
    if (p_ >= end_ || *p_ == '\n' || *p_ == '\r') error("line ends too early");
  }
  std::string path_;
  const char* p_;
  const char* end_;
  int line_ = 1;
};

template <typename T>
void write_array(std::ostream& out, const std::vector<T>& v) {
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

template <typename T>
void read_array(std::istream& in, std::vector<T>& v, size_t n, const std::string& path) {
  v.resize(n);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) fail(path, ": vocabulary file is truncated");
}

}  // namespace

Vocabulary load_dbow2_text(const std::string& path) {
  const std::string text = read_all(path);
  TextCursor c(path, text);
  if (!c.next_line()) c.error("empty vocabulary file");
  const long k = c.integer("k"), L = c.integer("L"), scoring = c.integer("scoring"), weighting = c.integer("weighting");
  c.end_of_line();
  if (k < 2 || k > 20 || L < 1 || L > 10 || scoring < 0 || scoring > 5 || weighting < 0 || weighting > 3)
    c.error("header 'k L scoring weighting' out of range (k 2-20, L 1-10, scoring 0-5, weighting 0-3)");
  std::vector<Vocabulary::NodeRecord> records;
  while (c.next_line()) {
    Vocabulary::NodeRecord r;
    const long parent = c.integer("parent id"), leaf = c.integer("is_leaf");
    if (parent < 0 || parent > static_cast<long>(records.size())) c.error("parent id must name an earlier node or 0");
    if (leaf != 0 && leaf != 1) c.error("is_leaf must be 0 or 1");
    r.parent = static_cast<NodeId>(parent);
    r.is_leaf = leaf == 1;
    for (int i = 0; i < 32; ++i) {
      const long b = c.integer("descriptor byte");
      if (b < 0 || b > 255) c.error("descriptor byte outside 0-255");
      r.descriptor.set_byte(i, static_cast<uint8_t>(b));
    }
    r.weight = c.real("weight");
    if (!std::isfinite(r.weight)) c.error("weight must be finite");
    c.end_of_line();
    if (r.parent > 0 && records[r.parent - 1].is_leaf) c.error("parent is a leaf");
    records.push_back(r);
  }
  try {
    return Vocabulary::from_records(static_cast<int>(k), static_cast<int>(L), static_cast<Scoring>(scoring),
                                    static_cast<Weighting>(weighting), records);
  } catch (const Error& e) {
    fail(path, ": ", e.what());
  }
}

void save_dbow2_text(const std::string& path, const Vocabulary& vocabulary) {
  const auto records = vocabulary.records();
  write_file_atomic(path, [&](std::ostream& out) {
    out << vocabulary.k() << ' ' << vocabulary.L() << ' ' << static_cast<int>(vocabulary.scoring()) << ' '
        << static_cast<int>(vocabulary.weighting()) << '\n';
    char buf[32];
    for (const auto& r : records) {
      out << r.parent << ' ' << (r.is_leaf ? 1 : 0);
      for (int i = 0; i < 32; ++i) out << ' ' << static_cast<int>(r.descriptor.byte(i));
      std::snprintf(buf, sizeof buf, " %.17g\n", r.weight);
      out << buf;
    }
  });
}

void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary) {
  const Vocabulary::Layout l = vocabulary.layout();
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(kMagic, sizeof kMagic);
    const uint32_t header[5] = {static_cast<uint32_t>(vocabulary.k()), static_cast<uint32_t>(vocabulary.L()),
                                static_cast<uint32_t>(vocabulary.scoring()),
                                static_cast<uint32_t>(vocabulary.weighting()),
                                static_cast<uint32_t>(l.descriptor.size())};
    out.write(reinterpret_cast<const char*>(header), sizeof header);
    write_array(out, l.descriptor), write_array(out, l.weight), write_array(out, l.parent);
    write_array(out, l.first_child), write_array(out, l.n_children), write_array(out, l.word);
    write_array(out, l.file_order);
  });
}

Vocabulary load_vocabulary_binary(const std::string& path) {
  require_input_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open vocabulary file");
  char magic[8] = {};
  uint32_t h[5] = {};
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(h), sizeof h);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0) fail(path, ": not an NB vocabulary file");
  // The same ranges as the text header; a tree of depth L and branching k has at most sum k^l nodes.
  const uint32_t k = h[0], L = h[1], n = h[4];
  if (k < 2 || k > 20 || L < 1 || L > 10 || h[2] > 5 || h[3] > 3)
    fail(path, ": corrupt vocabulary header: k ", k, ", L ", L, ", scoring ", h[2], ", weighting ", h[3],
         " (k 2-20, L 1-10, scoring 0-5, weighting 0-3)");
  double max_nodes = 0;
  for (uint32_t l = 0; l <= L; ++l) max_nodes += std::pow(double(k), double(l));
  if (n < 2 || n > std::min(max_nodes, double(1u << 28)))
    fail(path, ": corrupt vocabulary header: ", n, " nodes (k ", k, ", L ", L, " allow 2 to ",
         std::min(max_nodes, double(1u << 28)), ")");
  // The size is checked before any allocation: a corrupt count must not make the loader reserve gigabytes.
  const uintmax_t expected = sizeof magic + sizeof h +
                             uintmax_t{n} * (sizeof(Descriptor) + sizeof(double) + 4 * sizeof(uint32_t)) +
                             uintmax_t{n - 1} * sizeof(NodeId);
  const uintmax_t actual = std::filesystem::file_size(path);
  if (actual != expected)
    fail(path, ": vocabulary file is ", actual < expected ? "truncated" : "longer than its header says", ": ", actual,
         " bytes, the header's ", n, " nodes take ", expected);
  Vocabulary::Layout l;
  read_array(in, l.descriptor, n, path), read_array(in, l.weight, n, path), read_array(in, l.parent, n, path);
  read_array(in, l.first_child, n, path), read_array(in, l.n_children, n, path), read_array(in, l.word, n, path);
  read_array(in, l.file_order, n - 1, path);
  for (size_t u = 0; u < n; ++u)
    if (!std::isfinite(l.weight[u])) fail(path, ": node ", u, " has a non-finite weight ", l.weight[u]);
  try {
    return Vocabulary::from_layout(static_cast<int>(k), static_cast<int>(L), static_cast<Scoring>(h[2]),
                                   static_cast<Weighting>(h[3]), std::move(l));
  } catch (const Error& e) {
    fail(path, ": ", e.what());
  }
}

Vocabulary load_vocabulary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open vocabulary file");
  char magic[8] = {};
  in.read(magic, sizeof magic);
  if (in && std::memcmp(magic, kMagic, sizeof kMagic) == 0) return load_vocabulary_binary(path);
  return load_dbow2_text(path);
}

void save_vocabulary(const std::string& path, const Vocabulary& vocabulary) {
  const bool text = path.size() >= 4 && path.compare(path.size() - 4, 4, ".txt") == 0;
  text ? save_dbow2_text(path, vocabulary) : save_vocabulary_binary(path, vocabulary);
}

}  // namespace nb::place

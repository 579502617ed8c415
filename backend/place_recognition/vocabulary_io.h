// Vocabulary files: our compact binary format (bulk arrays, fast to load) and the DBoW2 / ORB-SLAM2 text
// format (ORBvoc.txt): a header line "k L scoring weighting", then one line per node in file order:
// "parent is_leaf d0 .. d31 weight" (descriptor bytes as decimal integers; node ids count lines from 1).
#pragma once
#include <string>

#include "backend/place_recognition/vocabulary.h"

namespace nb::place {

Vocabulary load_dbow2_text(const std::string& path);  // nb::Error naming path:line on malformed input
void save_dbow2_text(const std::string& path, const Vocabulary& vocabulary);
Vocabulary load_vocabulary_binary(const std::string& path);
void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary);

// Either format: the binary one is recognised by its magic bytes, anything else is read as DBoW2 text.
Vocabulary load_vocabulary(const std::string& path);
// By extension: ".txt" writes the DBoW2 text format, anything else the binary format. Atomic.
void save_vocabulary(const std::string& path, const Vocabulary& vocabulary);

}  // namespace nb::place

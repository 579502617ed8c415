// Vocabulary files: our compact binary format (bulk arrays, fast to load) and the DBoW2 / ORB-SLAM2 text
// format (ORBvoc.txt): "k L scoring weighting", then per node "parent is_leaf d0 .. d31 weight".
#pragma once
#include <string>

#include "backend/place_recognition/vocabulary.h"

namespace nb::place {

// Node ids are line numbers counted from 1 below the header (0 = root), descriptor bytes decimal integers.
// Malformed input: nb::Error naming path:line. Binary files: header ranges as the text format's, the node
// count within k and L's bound and the file size equal to what the header implies, checked before reading.
Vocabulary load_dbow2_text(const std::string& path);
void save_dbow2_text(const std::string& path, const Vocabulary& vocabulary);
Vocabulary load_vocabulary_binary(const std::string& path);
void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary);

// Either format: the binary one is recognised by its magic bytes, anything else is read as DBoW2 text.
Vocabulary load_vocabulary(const std::string& path);
// By extension: ".txt" writes the DBoW2 text format, anything else the binary format. Atomic.
void save_vocabulary(const std::string& path, const Vocabulary& vocabulary);

}  // namespace nb::place

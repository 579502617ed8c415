// Checks of the paths an app reads and writes, made before any work: inputs must be files, output
// folders must be creatable, and no output may overwrite an input or another output of the same run.
#pragma once
#include <string>
#include <vector>

namespace nb {

// A path with the option (or role) that named it, for messages: {"--json", "out.json"}.
struct NamedPath {
  std::string role, path;
};

// nb::Error unless `path` exists and is not a folder (files, devices and pipes are readable).
void require_input_file(const std::string& path);
// create_directories with an nb::Error naming the path and the system's reason (permission, a file in the way).
void create_output_dir(const std::string& path);
// nb::Error when an output is the same file as an input (same path, symlink or hard link) or two outputs
// name one file, and creates the outputs' folders, so that an unwritable place fails now and not after the
// work. Empty paths are skipped; outputs that are devices or pipes (/dev/null) may repeat.
void check_outputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs);

// The rule of the tools that write a folder of their own outputs (nb_train's out_dir, nb_export, nb_infer
// --out, nb_prepare's cache): they never write through a link inside it, which could reach an input or
// another run's file; an output that is a symbolic link (dangling or not) is an nb::Error naming it and its
// target. Single-file outputs elsewhere (nb_eval --json) may be links: their targets are replaced.
void refuse_linked_outputs(const std::vector<NamedPath>& outputs);
// The same for every entry below `dir`, for a tool that writes a whole tree (nothing when `dir` is absent).
void refuse_links_below(const std::string& dir, const std::string& role);

}  // namespace nb

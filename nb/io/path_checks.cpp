#include "nb/io/path_checks.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>

#include "nb/base/error.h"

namespace nb {
namespace fs = std::filesystem;
namespace {

// What a path names: the file's identity when it exists (so that symlinks and hard links compare equal),
// else its absolute normalised spelling.
struct Resolved {
  const NamedPath* named = nullptr;
  std::optional<std::pair<dev_t, ino_t>> id;
  bool directory = false, special = false;  // special: a device, pipe or socket
  std::string spelling() const {
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(named->path, ec);
    return ec ? fs::absolute(named->path).lexically_normal().string() : p.string();
  }
};

Resolved resolve(const NamedPath& p) {
  Resolved r;
  r.named = &p;
  struct stat st {};
  if (::stat(p.path.c_str(), &st) == 0) {
    r.id = std::make_pair(st.st_dev, st.st_ino);
    r.directory = S_ISDIR(st.st_mode);
    r.special = !S_ISREG(st.st_mode) && !r.directory;
  }
  return r;
}

bool same_file(const Resolved& a, const Resolved& b) {
  if (a.id && b.id) return *a.id == *b.id;
  return !a.id && !b.id && a.spelling() == b.spelling();  // an existing file is never a missing one
}

[[noreturn]] void fail_linked(const std::string& role, const fs::path& link) {
  std::error_code ec;
  const fs::path target = fs::read_symlink(link, ec);
  fail(role, " ", link.string(), ": a link (to ", ec ? std::string("?") : target.string(),
       "); the tool writes its output folder's own files, never through links: remove the link");
}

}  // namespace

void refuse_linked_outputs(const std::vector<NamedPath>& outputs) {
  std::error_code ec;
  for (const NamedPath& p : outputs)
    if (!p.path.empty() && fs::is_symlink(fs::symlink_status(p.path, ec))) fail_linked(p.role, p.path);
}

void refuse_links_below(const std::string& dir, const std::string& role) {
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(dir, ec))) return;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_symlink(ec)) fail_linked(role, it->path());
  if (ec) fail(role, " ", dir, ": cannot list the folder: ", ec.message());
}

void require_input_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail("cannot open ", path, ": ", std::strerror(errno));
  if (S_ISDIR(st.st_mode)) fail(path, ": is a folder, expected a file");
}

void create_output_dir(const std::string& path) {
  if (path.empty()) return;
  // The nearest existing ancestor: a file there is named, not reported as "File exists" of the whole path.
  fs::path existing = fs::absolute(path);
  std::error_code ec;
  while (!fs::exists(existing, ec) && existing.has_parent_path() && existing != existing.parent_path())
    existing = existing.parent_path();
  if (!fs::is_directory(existing, ec))
    fail("cannot create the folder ", path, ": ", existing.string(), " is not a folder");
  fs::create_directories(path, ec);
  if (ec) fail("cannot create the folder ", path, ": ", ec.message());
  if (::access(path.c_str(), W_OK | X_OK) != 0) fail("cannot write in the folder ", path, ": ", std::strerror(errno));
}

void check_outputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs) {
  std::vector<Resolved> in, out;
  for (const NamedPath& p : inputs)
    if (!p.path.empty()) in.push_back(resolve(p));
  for (const NamedPath& p : outputs)
    if (!p.path.empty()) out.push_back(resolve(p));
  for (size_t k = 0; k < out.size(); ++k) {
    const Resolved& o = out[k];
    if (o.directory) fail(o.named->role, " ", o.named->path, ": is a folder, expected a file name");
    if (o.special) continue;  // written through, never replaced (atomic_file.h)
    create_output_dir(fs::absolute(o.named->path).parent_path().string());
    for (const Resolved& i : in)
      if (same_file(o, i))
        fail(o.named->role, " ", o.named->path, " is also the input ", i.named->role, " (", i.named->path,
             "): refusing to overwrite an input; write the output elsewhere");
    for (size_t j = 0; j < k; ++j)
      if (same_file(o, out[j]))
        fail(out[j].named->role, " and ", o.named->role, " both name ", o.named->path,
             ": give each output its own file");
  }
}

}  // namespace nb

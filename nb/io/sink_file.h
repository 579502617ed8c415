// A file written through a byte sink with write(2) and fsync, for serialisers that take a writer function
// (torch archives and TorchScript modules) and would abort on a short write instead of reporting it.
#pragma once
#include <cstddef>
#include <functional>
#include <string>

namespace nb {

using ByteSink = std::function<size_t(const void*, size_t)>;

// Creates `path`, calls `produce` with a sink into it, then fsyncs and closes. The sink reports every byte
// as written and remembers the first error (torch's writers throw from a destructor after a short write:
// std::terminate), which becomes an nb::Error "cannot write <what>: <reason>" once `produce` returns.
void write_through_sink(const std::string& path, const std::string& what,
                        const std::function<void(const ByteSink&)>& produce);

}  // namespace nb

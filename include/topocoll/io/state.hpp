#pragma once
// Saving and loading a whole topological collection (its complex, every field with
// its presence mask and policies, the symbol table and the record types) in HDF5.
// The layout is documented in docs/format.md and readable with plain h5py.
#include <filesystem>

#include "topocoll/complex/complex.hpp"

namespace topocoll {

/// Writes `complex` to `path`, through a temporary file in the same directory that
/// is renamed into place: a failed write never leaves a partial file under `path`.
/// Throws IoError naming the path.
void save(const Complex& complex, const std::filesystem::path& path);

/// Reads a file written by save(). A missing, foreign, truncated, malformed or
/// newer-version file throws IoError naming the file and the dataset at fault.
Complex load(const std::filesystem::path& path);

/// The format version this build writes (it also reads version 1, whose strings were
/// variable-length; version 2's are fixed-length, see docs/format.md).
inline constexpr std::int64_t state_format_version = 2;

}  // namespace topocoll

#pragma once
// A trajectory in one HDF5 file, frame after frame, whose topology may change
// between frames, with an XDMF sidecar that ParaView opens as a time series
// (hexahedra in 3D, quads or triangles in 2D, in VTK node order).
//
// The HDF5 file is written under a temporary name and renamed into place by
// close(), with the XDMF file next to it: an interrupted run leaves no truncated
// file under the final names. Layout: docs/format.md.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "topocoll/complex/complex.hpp"

namespace topocoll {

struct TimeSeriesOptions {
  /// Fields written with every frame, as (dimension, name). Empty: every field of
  /// the vertices and of the cells the XDMF grid shows.
  std::vector<std::pair<int, std::string>> fields;
};

class TimeSeriesWriter {
 public:
  /// `path` is the HDF5 file; the sidecar is the same path with extension .xdmf.
  explicit TimeSeriesWriter(const std::filesystem::path& path, TimeSeriesOptions options = {});
  /// Closes the series if close() was not called and no write failed; a series
  /// whose write failed is discarded.
  ~TimeSeriesWriter();
  TimeSeriesWriter(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter& operator=(const TimeSeriesWriter&) = delete;

  /// Appends a frame at `time`; the topology is written again only if it changed.
  void write(const Complex& complex, double time);
  /// Finishes both files and moves them into place.
  void close();

  std::size_t frames() const;
  std::size_t topologies() const;
  const std::filesystem::path& path() const;
  std::filesystem::path xdmf_path() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace topocoll

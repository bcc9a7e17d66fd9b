#pragma once
// A trajectory in one HDF5 file, frame after frame, whose topology may change
// between frames, with an XDMF sidecar that ParaView opens as a time series
// (hexahedra in 3D, quads or triangles in 2D, in VTK node order).
//
// Frames are written to a working copy under a temporary name, and published
// (flushed) under the final name every `flush_seconds` and by close(): a run
// killed at any moment leaves, under the final names, a whole series holding
// every frame up to the last flush, never a truncated file. Layout and what a
// killed run leaves: docs/format.md.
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
  /// Seconds between flushes: a frame written this long after the last flush is
  /// flushed with it. 0: every frame; infinity: at close only. A flush writes the
  /// frames since the last one a second time (the working copy catches up with the
  /// published file), so flushing costs one more write of each frame.
  double flush_seconds = 5.0;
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
  /// Publishes the frames written so far under the final names (see flush_seconds).
  void flush();
  /// Finishes both files and moves them into place (status "complete").
  void close();

  std::size_t frames() const;
  /// Frames the file under the final name holds.
  std::size_t flushed_frames() const;
  std::size_t topologies() const;
  const std::filesystem::path& path() const;
  std::filesystem::path xdmf_path() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace topocoll

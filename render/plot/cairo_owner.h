// Owners of Cairo's C objects, and the write function that collects a stream in memory, shared
// by the figure writers (render/plot/writers.cc) and the report's PDF (src/report/pdf.cc).
#pragma once
#include <cairo.h>

#include <memory>
#include <string>

namespace recoil::plot {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

/// A cairo_write_func_t appending to the std::string its closure points to. Cairo 1.16's PDF
/// and SVG surfaces abort the process (an assertion in cairo-array.c) when a write to their
/// file fails half-way (a full disk), so Cairo never writes files here: the bytes are collected
/// and written by files::write_atomic, which reports a failure as an OutputError (exit 4).
cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length);

}  // namespace recoil::plot

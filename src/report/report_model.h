// The report model: everything a per-configuration engineering report says, as plain data,
// with every number already formatted for display. Both writers (HTML from templates/ and
// the Cairo/Pango PDF) render this one model, so the two can never disagree.
#pragma once
#include <string>
#include <variant>
#include <vector>

#include "render/plot/spec.h"

namespace recoil::report {

/// A paragraph of plain text (escaped by the writers; no markup).
struct Paragraph {
  std::string text;
  bool lead = false;  ///< the report's key statement (e.g. a verdict): larger, boxed
};

/// Tone of a table cell, for colouring (pass/fail of a design limit or a finding).
enum class Tone { Plain, Number, Pass, Fail, Muted };

struct Cell {
  std::string text;
  Tone tone = Tone::Plain;
  std::string href{};  ///< a link (relative), shown on the text in the HTML; "" = none
};

inline Cell num_cell(const std::string& s) { return {s, Tone::Number}; }
inline Cell text_cell(const std::string& s) { return {s, Tone::Plain}; }

struct Table {
  std::string caption;              ///< shown above the table
  std::vector<std::string> header;  ///< column titles (with units where they apply)
  std::vector<std::vector<Cell>> rows;
  std::vector<double> widths;  ///< relative column widths for the PDF (empty: equal)
};

/// A figure: its spec (drawn as vector graphics in the PDF) and the PNG beside index.html.
struct Figure {
  std::string id;  ///< file stem, e.g. "time_histories"
  std::string title;
  std::string caption;  ///< one or two sentences: what the reader should see
  plot::Figure spec;
  double aspect = 0.6;  ///< height / width
  std::string png;      ///< path relative to the report directory, e.g. "plots/time_histories.png"
};

/// The animation: numbered PNG frames for the HTML player, a contact sheet for the PDF.
struct Animation {
  std::vector<std::string> frames;  ///< relative paths, in order
  std::vector<std::string> labels;  ///< one per frame, e.g. "t = 1.25 ms, free recoil"
  double fps = 24;                  ///< default playback rate of the HTML player
  std::string contact_sheet;        ///< relative path of the contact-sheet PNG
  double sheet_aspect = 0.5;        ///< its height / width
  std::string note;                 ///< e.g. "real scale" or "receiver motion x5"
  std::string video;                ///< relative path of the H.264 MP4 of the frames; empty: none (no ffmpeg)
};

using Block = std::variant<Paragraph, Table, Figure, Animation>;

struct Section {
  std::string id;     ///< anchor, e.g. "summary"
  std::string title;  ///< e.g. "2. Summary"
  std::vector<Block> blocks;
};

struct ReportModel {
  std::string name;                         ///< configuration name (output directory)
  std::string title;                        ///< configuration title
  std::string kind = "engineering report";  ///< what the document is, lower case (kicker, footer)
  /// Title block: label / value pairs (version, date, configuration hash, command, ...).
  std::vector<std::pair<std::string, std::string>> title_block;
  std::vector<Section> sections;
  /// Files beside index.html that the report links to (relative), e.g. "summary.json".
  std::vector<std::pair<std::string, std::string>> downloads;
};

}  // namespace recoil::report

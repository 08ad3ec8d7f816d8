// The report as a PDF composed with Cairo and Pango: A4 portrait, vector figures, real
// tables, running header and footer ("page N of M"), a first page with the title block and a
// table of contents (with page numbers and links), and the section outline of the PDF viewer.
#pragma once
#include <string>

#include "report/report_model.h"

namespace recoil::report {

/// Writes `m` as a PDF to `pdf_path` (directly; the caller writes the report directory aside
/// and renames it). `report_dir` is where the relative paths of the model point (the
/// animation's contact-sheet PNG is embedded from there).
///
/// Layout: A4 (595.28 x 841.89 pt), 20 mm margins, DejaVu Sans 9.5 pt body. The document is
/// laid out twice, the first time onto a discarded surface, so the contents page and the
/// footers know every page number. Figures are drawn as vector graphics at the text width
/// and `Figure::aspect`, their own title/caption from the report Figure (the spec's title and
/// caption are dropped when the report Figure has one, so nothing is printed twice).
/// Deterministic: no clock; the PDF creation date comes from a title-block entry labelled
/// "date" (YYYY-MM-DD[ HH:MM[:SS]]), and is omitted when there is none.
///
/// Throws recoil::OutputError "cannot write PDF '<pdf_path>': <reason>" when Cairo fails
/// (e.g. an unwritable path), when the contact sheet cannot be read (naming it), when a
/// figure aspect is not positive, or when no font is found. A partly written file is removed.
void write_pdf(const ReportModel& m, const std::string& report_dir, const std::string& pdf_path);

}  // namespace recoil::report

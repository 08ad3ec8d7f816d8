#include "render/plot/palette.h"

#include <array>
#include <set>

namespace recoil::plot {
namespace {

// Okabe & Ito (2008), ordered for lines on white: yellow last (weak contrast).
constexpr std::array<Rgb, 8> kPalette{{
    {0x00 / 255.0, 0x72 / 255.0, 0xB2 / 255.0},  // blue
    {0xD5 / 255.0, 0x5E / 255.0, 0x00 / 255.0},  // vermillion
    {0x00 / 255.0, 0x9E / 255.0, 0x73 / 255.0},  // bluish green
    {0xCC / 255.0, 0x79 / 255.0, 0xA7 / 255.0},  // reddish purple
    {0xE6 / 255.0, 0x9F / 255.0, 0x00 / 255.0},  // orange
    {0x56 / 255.0, 0xB4 / 255.0, 0xE9 / 255.0},  // sky blue
    {0x00 / 255.0, 0x00 / 255.0, 0x00 / 255.0},  // black
    {0xF0 / 255.0, 0xE4 / 255.0, 0x42 / 255.0},  // yellow
}};

}  // namespace

int palette_size() { return static_cast<int>(kPalette.size()); }

Rgb palette_color(int index) {
  const int n = palette_size();
  return kPalette[static_cast<size_t>(((index % n) + n) % n)];
}

SeriesColors::SeriesColors(const Figure& fig) {
  std::vector<const Series*> all;
  for (const auto& panel : fig.panels)
    if (const auto* xy = std::get_if<XYPanel>(&panel))
      for (const auto& s : xy->series) all.push_back(&s);

  // Explicit colours first: they are taken, and they bind their label.
  std::set<int> taken;
  for (const Series* s : all) {
    if (s->color < 0) continue;
    taken.insert(s->color % palette_size());
    if (!s->label.empty()) by_label_.emplace(s->label, s->color);
  }

  // Then the rest, in order of first appearance, skipping taken entries while any is free.
  int next = 0;
  auto take_next = [&] {
    if (static_cast<int>(taken.size()) < palette_size())
      while (taken.count(next % palette_size())) ++next;
    taken.insert(next % palette_size());
    return next++;
  };
  for (const Series* s : all) {
    if (s->color >= 0) continue;
    if (s->label.empty())
      unlabelled_[s] = take_next();
    else if (!by_label_.count(s->label))
      by_label_[s->label] = take_next();
  }
}

int SeriesColors::index(const Series& s) const {
  if (s.color >= 0) return s.color;
  if (s.label.empty()) {
    auto it = unlabelled_.find(&s);
    return it == unlabelled_.end() ? 0 : it->second;
  }
  auto it = by_label_.find(s.label);
  return it == by_label_.end() ? 0 : it->second;
}

}  // namespace recoil::plot

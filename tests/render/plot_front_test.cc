// The program's side of the plot module (report/plot_module.h) in one process: Cairo is mapped
// only once the first figure is written, and the first figures written from several threads at
// once load the module once and all arrive whole.
#include <gtest/gtest.h>
#include <link.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "render/plot/writers.h"
#include "tests/app/cli_support.h"
#include "tests/plot/figures.h"

namespace {

using namespace recoil;

// How many shared objects of this process have `part` in their path (dl_iterate_phdr).
int mapped(const std::string& part) {
  struct Query {
    std::string part;
    int count = 0;
  } q{part};
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        auto* query = static_cast<Query*>(data);
        if (info->dlpi_name && std::string(info->dlpi_name).find(query->part) != std::string::npos) ++query->count;
        return 0;
      },
      &q);
  return q.count;
}

bool is_png(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  char head[8] = {};
  in.read(head, sizeof head);
  return in.gcount() == 8 && std::string(head, 8) == "\x89PNG\r\n\x1a\n" && std::filesystem::file_size(p) > 1000;
}

TEST(PlotFront, CairoIsMappedOnlyOnceTheFirstFigureIsWritten) {
  cli::TempDir dir;
  EXPECT_EQ(mapped("libcairo"), 0);
  EXPECT_EQ(mapped("librecoil_plot_module"), 0);
  plot::write_png(plot::test::three_panels(), (dir.path / "a.png").string(), 480, 320, 1.0);
  EXPECT_TRUE(is_png(dir.path / "a.png"));
  EXPECT_EQ(mapped("librecoil_plot_module"), 1);
  EXPECT_GE(mapped("libcairo"), 1);
}

TEST(PlotFront, TheFirstFiguresFromEightThreadsAtOnceAllArriveWhole) {
  cli::TempDir dir;
  const plot::Figure fig = plot::test::three_panels();
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] {
      const std::string base = (dir.path / ("f" + std::to_string(i))).string();
      plot::write_png(fig, base + ".png", 480, 320, 1.0);
      plot::write_pdf(fig, base + ".pdf", 480, 320);
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(mapped("librecoil_plot_module"), 1);
  for (int i = 0; i < 8; ++i) {
    const std::filesystem::path base = dir.path / ("f" + std::to_string(i));
    EXPECT_TRUE(is_png(base.string() + ".png")) << i;
    EXPECT_EQ(cli::slurp(base.string() + ".pdf").substr(0, 5), "%PDF-") << i;
  }
}

}  // namespace

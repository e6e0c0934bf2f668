// HDF5 result files: layout, units, round trip, and never a half-written file under the final name.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "grainflow/solver/io/result_file.hpp"

namespace grainflow::io {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("grainflow-io-" + std::to_string(::getpid()) + "-" + name);
}

TEST(ResultFile, WritesAndReadsBackEveryPart) {
  const auto path = temp_path("full.h5");
  {
    ResultWriter w(path);
    w.set_attribute("spec", std::string(R"({"a":1})"));
    w.set_attribute("spec_hash", std::string("abc"));
    w.set_attribute("wall_time_s", 12.5);
    w.set_attribute("threads", std::int64_t{2});
    w.declare_series("t", "s");
    w.declare_series("front_x", "m");
    for (int i = 0; i < 3000; ++i) w.append_series({{"t", 0.01 * i}, {"front_x", 0.1 + 1e-4 * i}});
    const std::vector<double> x{0.001, 0.003, 0.005};
    w.set_profile_bins(x);
    w.append_profile(0.0, std::vector<double>{0.05, 0.05, 0.0});
    w.append_profile(1.0, std::vector<double>{0.04, 0.03, 0.01}, std::vector<double>{0.07, 0.07, 0.071});
    const std::vector<std::uint32_t> id{7, 9};
    const std::vector<double> position{0, 1, 2, 3, 4, 5}, velocity{0, 0, 0, 1, 1, 1}, radius{0.4, 0.5};
    const std::vector<std::int32_t> strip{0, 3};
    const std::vector<double> solid(2 * 1 * 3, 0.25);
    const double origin[3] = {0.0, 0.0, 0.0};
    const double spacing[3] = {0.01, 0.01, 0.01};
    w.set_grid(origin, spacing);
    w.write_snapshot(0, 0.1, 1.4, {id, position, velocity, radius, strip},
                     {{"solid_fraction", "1", {2, 1, 3}, solid}});
    EXPECT_FALSE(std::filesystem::exists(path)) << "the final name appears only on finish()";
    EXPECT_TRUE(std::filesystem::exists(w.partial_path()));
    w.finish();
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
  // The XDMF sidecar names the datasets of the file beside it (ParaView opens it directly).
  auto xmf = path;
  xmf.replace_extension(".xmf");
  std::ifstream xin(xmf);
  ASSERT_TRUE(xin) << xmf;
  const std::string xdmf((std::istreambuf_iterator<char>(xin)), std::istreambuf_iterator<char>());
  EXPECT_NE(xdmf.find(path.filename().string() + ":/snapshots/0/particles/position"), std::string::npos)
      << xdmf;
  EXPECT_NE(xdmf.find("TopologyType=\"3DCoRectMesh\" Dimensions=\"3 2 4\""), std::string::npos) << xdmf;
  EXPECT_NE(xdmf.find("/fields/solid_fraction"), std::string::npos);
  std::filesystem::remove(xmf);
  ResultReader r(path);
  EXPECT_EQ(r.string_attribute("spec"), R"({"a":1})");
  EXPECT_EQ(r.string_attribute("spec_hash"), "abc");
  EXPECT_DOUBLE_EQ(r.number_attribute("wall_time_s"), 12.5);
  EXPECT_DOUBLE_EQ(r.number_attribute("threads"), 2.0);
  const auto names = r.series_names();
  EXPECT_EQ(names, (std::vector<std::string>{"front_x", "t"}));
  const auto t = r.series("t");
  ASSERT_EQ(t.size(), 3000u);
  EXPECT_DOUBLE_EQ(t[2999], 29.99);
  EXPECT_EQ(r.series_units("front_x"), "m");
  std::vector<std::size_t> dims;
  const auto h = r.dataset("profiles/h", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_DOUBLE_EQ(h[5], 0.01);
  const auto eta = r.dataset("profiles/eta", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(r.snapshot_count(), 1u);
  const auto pos = r.dataset("snapshots/0/particles/position", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_DOUBLE_EQ(pos[4], 4.0);
  EXPECT_DOUBLE_EQ(r.dataset("snapshots/0/particles/id")[1], 9.0);
  EXPECT_DOUBLE_EQ(r.dataset("snapshots/0/fields/solid_fraction", &dims)[3], 0.25);
  EXPECT_EQ(dims, (std::vector<std::size_t>{2, 1, 3}));
  std::filesystem::remove(path);
}

TEST(ResultFile, AnUnfinishedWriterNeverLeavesTheFinalName) {
  const auto path = temp_path("crash.h5");
  {
    ResultWriter w(path);
    w.declare_series("t", "s");
    w.append_series({{"t", 1.0}});
  }  // destroyed without finish(), as when a run fails
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::exists(path.string() + ".partial"));
  std::filesystem::remove(path.string() + ".partial");
}

TEST(ResultFile, SeriesStayEqualLength) {
  const auto path = temp_path("series.h5");
  ResultWriter w(path);
  w.declare_series("t", "s");
  w.declare_series("front_x", "m");
  EXPECT_THROW(w.append_series({{"t", 1.0}}), std::logic_error);
  EXPECT_THROW(w.append_series({{"t", 1.0}, {"front_x", 0.1}, {"extra", 2.0}}), std::logic_error);
  w.append_series({{"t", 1.0}, {"front_x", 0.1}});
  EXPECT_EQ(w.series_length(), 1u);
  EXPECT_THROW(w.declare_series("late", "1"), std::logic_error);
  std::filesystem::remove(w.partial_path());
}

TEST(ResultFile, UnwritablePathIsAClearError) {
  try {
    ResultWriter w("/nonexistent-dir/x.h5");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.h5.partial"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace grainflow::io

#include "stereomap/vision/labelling.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "stereomap/vision/reference_stages.h"
#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;

struct Labelled {
  Labelling labelling;
  LabelStats stats;
};

Labelled label(ConstDisparityView img, int min_level = 1) {
  Labelled r;
  r.stats = label_objects({.min_level = min_level}, img, r.labelling);
  return r;
}

// Label image as text: '.' for 0, otherwise the label.
std::string labels_text(const Labelling& l) {
  std::string s;
  for (int y = 0; y < l.labels.height(); ++y) {
    s += "\n";
    for (int x = 0; x < l.labels.width(); ++x) {
      s += l.labels(x, y) ? std::to_string(l.labels(x, y)) : std::string(".");
      s += ' ';
    }
  }
  return s;
}

TEST(Labelling, A3x3BlockIsOneObjectWithItsBoxAndCount) {
  Disparity img = parse_levels(R"(
    .  .  .  .  .
    .  4  4  4  .
    .  4  4  4  .
    .  4  4  4  .
    .  .  .  .  .)");
  auto r = label(img.view());
  ASSERT_EQ(r.labelling.objects.size(), 1u);
  const LabelledObject& o = r.labelling.objects[0];
  EXPECT_EQ(o.level, 4);
  EXPECT_EQ(o.label, 1);
  EXPECT_EQ((std::array{o.min_x, o.max_x, o.min_y, o.max_y}), (std::array{1, 3, 1, 3}));
  EXPECT_EQ(o.pixel_count, 9);
  EXPECT_EQ(o.seed, (PixelPoint{2, 2}));
  EXPECT_EQ(r.stats.objects, 1);
  EXPECT_EQ(r.stats.pixels_labelled, 9);
  EXPECT_EQ(r.stats.pixels_unlabelled, 0);
  EXPECT_EQ(r.stats.max_level, 4);
}

TEST(Labelling, ObjectsWithoutAPixelWhose4NeighboursShareItsLevelAreIgnored) {
  // Two pixels thick everywhere: no seed, so nothing is labelled (the thesis's 3×3 rule).
  Disparity img = parse_levels(R"(
    .  .  .  .  .  .
    .  6  6  6  6  .
    .  6  6  6  6  .
    .  .  .  .  .  .)");
  auto r = label(img.view());
  EXPECT_TRUE(r.labelling.objects.empty());
  EXPECT_EQ(r.stats.pixels_unlabelled, 8);
  // A plus sign has exactly one seed, its centre, and all five pixels are filled.
  Disparity plus = parse_levels(R"(
    .  .  .  .  .
    .  .  6  .  .
    .  6  6  6  .
    .  .  6  .  .
    .  .  .  .  .)");
  auto p = label(plus.view());
  ASSERT_EQ(p.labelling.objects.size(), 1u);
  EXPECT_EQ(p.labelling.objects[0].pixel_count, 5);
  EXPECT_EQ(p.labelling.objects[0].seed, (PixelPoint{2, 2}));
}

TEST(Labelling, TheFillTakesThinPartsConnectedToTheSeed) {
  // A 3×3 block with a one-pixel tail going right and down: the tail is not a seed but is
  // 4-connected to the block, so it belongs to the object; the diagonal pixel does not.
  Disparity img = parse_levels(R"(
    .  .  .  .  .  .  .
    .  5  5  5  5  5  .
    .  5  5  5  .  5  .
    .  5  5  5  .  5  .
    .  .  .  .  .  .  5)");
  auto r = label(img.view());
  ASSERT_EQ(r.labelling.objects.size(), 1u);
  const LabelledObject& o = r.labelling.objects[0];
  EXPECT_EQ(o.pixel_count, 13);
  EXPECT_EQ((std::array{o.min_x, o.max_x, o.min_y, o.max_y}), (std::array{1, 5, 1, 3}));
  EXPECT_EQ(r.labelling.labels(6, 4), 0);
  EXPECT_EQ(r.stats.pixels_unlabelled, 1);
}

TEST(Labelling, ObjectsTouchingTheBorderReachIt) {
  // Border pixels cannot be seeds (a neighbour is outside the image) but are filled.
  Disparity img = parse_levels(R"(
    3  3  3  .  .
    3  3  3  .  7
    3  3  3  7  7
    .  .  7  7  7
    .  .  7  7  7)");
  auto r = label(img.view());
  ASSERT_EQ(r.labelling.objects.size(), 2u) << labels_text(r.labelling);
  const LabelledObject& seven = r.labelling.objects[0];  // larger level first
  const LabelledObject& three = r.labelling.objects[1];
  EXPECT_EQ(seven.level, 7);
  EXPECT_EQ((std::array{seven.min_x, seven.max_x, seven.min_y, seven.max_y}),
            (std::array{2, 4, 1, 4}));
  EXPECT_EQ(seven.pixel_count, 9);
  EXPECT_EQ(three.level, 3);
  EXPECT_EQ((std::array{three.min_x, three.max_x, three.min_y, three.max_y}),
            (std::array{0, 2, 0, 2}));
  EXPECT_EQ(three.pixel_count, 9);

  Disparity full(9, 7, 2);
  auto f = label(full.view());
  ASSERT_EQ(f.labelling.objects.size(), 1u);
  EXPECT_EQ(f.labelling.objects[0].pixel_count, 63);
  EXPECT_EQ(f.labelling.objects[0].max_x, 8);
  EXPECT_EQ(f.labelling.objects[0].max_y, 6);
  // An image too small to have an interior pixel has no object.
  Disparity thin(9, 2, 2);
  EXPECT_TRUE(label(thin.view()).labelling.objects.empty());
}

TEST(Labelling, NestedObjectsAreSeparate) {
  // A ring of 4 around a hole that holds a block of 9 and a block of 4 that does not touch the
  // ring: three objects, the ring's box containing the others'.
  Disparity img = parse_levels(R"(
    4  4  4  4  4  4  4  4  4  4  4
    4  4  4  4  4  4  4  4  4  4  4
    4  4  4  .  .  .  .  .  4  4  4
    4  4  4  .  9  9  9  .  4  4  4
    4  4  4  .  9  9  9  .  4  4  4
    4  4  4  .  9  9  9  .  4  4  4
    4  4  4  .  .  .  .  .  4  4  4
    4  4  4  .  4  4  4  .  4  4  4
    4  4  4  .  4  4  4  .  4  4  4
    4  4  4  .  4  4  4  .  4  4  4
    4  4  4  .  .  .  .  .  4  4  4
    4  4  4  4  4  4  4  4  4  4  4
    4  4  4  4  4  4  4  4  4  4  4)");
  auto r = label(img.view());
  ASSERT_EQ(r.labelling.objects.size(), 3u) << labels_text(r.labelling);
  const auto& o = r.labelling.objects;
  EXPECT_EQ(o[0].level, 9);
  EXPECT_EQ(o[0].pixel_count, 9);
  EXPECT_EQ(o[1].level, 4);  // the ring: its seed (1, 1) comes first in raster order
  EXPECT_EQ(o[1].seed, (PixelPoint{1, 1}));
  EXPECT_EQ(o[1].pixel_count, 11 * 13 - 5 * 9);
  EXPECT_EQ((std::array{o[1].min_x, o[1].max_x, o[1].min_y, o[1].max_y}),
            (std::array{0, 10, 0, 12}));
  EXPECT_EQ(o[2].level, 4);
  EXPECT_EQ(o[2].pixel_count, 9);
  EXPECT_EQ((std::array{o[2].min_x, o[2].max_x, o[2].min_y, o[2].max_y}),
            (std::array{4, 6, 7, 9}));
  EXPECT_NE(r.labelling.labels(5, 8), r.labelling.labels(0, 0));
}

TEST(Labelling, AdjacentLevelsAreNotMerged) {
  Disparity img = parse_levels(R"(
    .  .  .  .  .  .  .  .
    .  5  5  5  6  6  6  .
    .  5  5  5  6  6  6  .
    .  5  5  5  6  6  6  .
    .  .  .  .  .  .  .  .)");
  auto r = label(img.view());
  ASSERT_EQ(r.labelling.objects.size(), 2u);
  EXPECT_EQ(r.labelling.objects[0].level, 6);
  EXPECT_EQ(r.labelling.objects[1].level, 5);
  EXPECT_EQ(r.labelling.objects[0].pixel_count, 9);
  EXPECT_EQ(r.labelling.objects[1].pixel_count, 9);
}

TEST(Labelling, LevelsBelowMinLevelAreNotExamined) {
  Disparity img(7, 5, 0);
  for (int y = 1; y < 4; ++y) {
    for (int x = 1; x < 4; ++x) img(x, y) = 3;
    for (int x = 4; x < 7; ++x) img(x, y) = 12;
  }
  auto r = label(img.view(), 10);
  ASSERT_EQ(r.labelling.objects.size(), 1u);
  EXPECT_EQ(r.labelling.objects[0].level, 12);
  EXPECT_EQ(r.labelling.labels(2, 2), 0);
  EXPECT_EQ(r.stats.pixels_labelled + r.stats.pixels_unlabelled, 9);
  EXPECT_EQ(r.stats.levels_examined, 3);
}

TEST(Labelling, AThousandObjectsGetAThousandLabels) {
  // 40 × 25 blocks of 3×3 on a 4-pixel pitch: far beyond the thesis's 234 byte labels.
  Disparity img(160, 100, 0);
  for (int by = 0; by < 25; ++by) {
    for (int bx = 0; bx < 40; ++bx) {
      for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) img(bx * 4 + x, by * 4 + y) = static_cast<std::uint8_t>(1 + (bx + by) % 20);
      }
    }
  }
  auto r = label(img.view());
  ASSERT_EQ(r.stats.objects, 1000);
  std::set<std::int32_t> labels;
  for (const auto& o : r.labelling.objects) {
    EXPECT_EQ(o.pixel_count, 9);
    EXPECT_EQ(o.max_x - o.min_x, 2);
    labels.insert(o.label);
    EXPECT_EQ(r.labelling.labels(o.seed.x, o.seed.y), o.label);
  }
  EXPECT_EQ(labels.size(), 1000u);
  EXPECT_EQ(*labels.rbegin(), 1000);
  for (std::size_t i = 1; i < r.labelling.objects.size(); ++i) {
    EXPECT_GE(r.labelling.objects[i - 1].level, r.labelling.objects[i].level);
  }
}

TEST(Labelling, A400x400ObjectAndASerpentineNeedNoRecursion) {
  Disparity big(402, 402, 0);
  for (int y = 1; y <= 400; ++y) {
    for (int x = 1; x <= 400; ++x) big(x, y) = 20;
  }
  auto r = label(big.view());
  ASSERT_EQ(r.labelling.objects.size(), 1u);
  EXPECT_EQ(r.labelling.objects[0].pixel_count, 160000);
  EXPECT_EQ((std::array{r.labelling.objects[0].min_x, r.labelling.objects[0].max_x}),
            (std::array{1, 400}));

  // A 3-pixel-wide corridor that winds through a 400×400 image: the worst case for the fill's
  // stack. It must be one object, exactly as the breadth-first reference finds it.
  Disparity snake(400, 400, 0);
  for (int band = 0; band * 6 + 3 <= 400; ++band) {
    for (int y = band * 6; y < band * 6 + 3; ++y) {
      for (int x = 0; x < 400; ++x) snake(x, y) = 9;
    }
    const int link_x = band % 2 ? 0 : 397;  // connect to the next band at alternating ends
    for (int y = band * 6 + 3; y < std::min(400, band * 6 + 6); ++y) {
      for (int x = link_x; x < link_x + 3; ++x) snake(x, y) = 9;
    }
  }
  auto s = label(snake.view());
  const Labelling ref = reference::label_objects(snake.view(), 1);
  ASSERT_EQ(s.labelling.objects.size(), 1u);
  ASSERT_EQ(ref.objects.size(), 1u);
  EXPECT_EQ(s.labelling.objects[0].pixel_count, ref.objects[0].pixel_count);
  EXPECT_EQ(s.labelling.labels, ref.labels);
}

TEST(Labelling, EmptyImagesHaveNoObjects) {
  Disparity empty;
  auto e = label(empty.view());
  EXPECT_EQ(e.stats.objects, 0);
  EXPECT_EQ(e.stats.max_level, 0);
  EXPECT_EQ(e.stats.levels_examined, 0);
  Disparity zeros(5, 5, 0);
  auto z = label(zeros.view());
  EXPECT_EQ(z.stats.objects, 0);
  EXPECT_EQ(z.labelling.labels, Image<std::int32_t>(5, 5, 0));
}

TEST(Labelling, ReusedBuffersGiveTheSameResult) {
  Labelling reused;
  for (std::uint32_t seed = 1; seed < 6; ++seed) {
    Disparity img = testing::random_levels(50 + static_cast<int>(seed), 40, 6, seed, 10, 0.1);
    label_objects({}, img.view(), reused);
    auto fresh = label(img.view());
    EXPECT_EQ(reused.labels, fresh.labelling.labels);
    ASSERT_EQ(reused.objects.size(), fresh.labelling.objects.size());
  }
}

TEST(Labelling, ValidateNamesFieldValueAndRule) {
  EXPECT_TRUE(validate(LabelOptions{}).is_ok());
  EXPECT_EQ(validate(LabelOptions{.min_level = 0}).message(),
            "labels.min_level = 0: must be in [1, 255]");
}

// The fast labelling against the thesis's per-level loop with breadth-first fills: the same
// objects in the same order, and the same label image once labels are matched by that order.
TEST(Labelling, MatchesThePerLevelReferenceOnRandomOddSizes) {
  std::uint32_t seed = 11;
  for (auto [w, h] : testing::odd_sizes()) {
    for (int min_level : {1, 4}) {
      for (int pad : {0, 2}) {
        // Few levels and low zero probability make large, irregular objects.
        Disparity in = testing::random_levels(w, h, 5, seed++, 9, 0.15);
        const Labelling ref = reference::label_objects(in.view(), min_level);
        auto padded = testing::padded_copy(in.view(), pad);
        Labelling got;
        const LabelStats stats = label_objects({.min_level = min_level}, padded.view, got);
        ASSERT_EQ(got.objects.size(), ref.objects.size()) << w << "x" << h;
        std::map<std::int32_t, std::int32_t> to_ref;
        for (std::size_t i = 0; i < ref.objects.size(); ++i) {
          const LabelledObject& a = got.objects[i];
          const LabelledObject& b = ref.objects[i];
          ASSERT_EQ(a.level, b.level);
          ASSERT_EQ(a.seed, b.seed);
          ASSERT_EQ(a.pixel_count, b.pixel_count);
          ASSERT_EQ((std::array{a.min_x, a.max_x, a.min_y, a.max_y}),
                    (std::array{b.min_x, b.max_x, b.min_y, b.max_y}));
          to_ref[a.label] = b.label;
        }
        to_ref[0] = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) ASSERT_EQ(to_ref.at(got.labels(x, y)), ref.labels(x, y));
        }
        EXPECT_EQ(stats.objects, static_cast<int>(ref.objects.size()));
      }
    }
  }
}

// Properties: labels partition the pixels of the examined levels into objects plus the
// unlabelled rest; an object's pixels all have its level; boxes and counts are those of the
// label image; an unlabelled pixel is never 4-connected at its level to an object.
TEST(Labelling, LabelsPartitionTheExaminedPixels) {
  for (std::uint32_t seed = 500; seed < 520; ++seed) {
    const int min_level = 1 + static_cast<int>(seed % 3);
    Disparity in = testing::random_levels(71, 53, 6, seed, 10, 0.1);
    Labelling l;
    const LabelStats stats = label_objects({.min_level = min_level}, in.view(), l);
    std::map<std::int32_t, const LabelledObject*> by_label;
    for (const auto& o : l.objects) by_label[o.label] = &o;
    ASSERT_EQ(by_label.size(), l.objects.size());
    std::map<std::int32_t, int> counts;
    std::map<std::int32_t, std::array<int, 4>> boxes;
    int unlabelled = 0;
    for (int y = 0; y < in.height(); ++y) {
      for (int x = 0; x < in.width(); ++x) {
        const int v = in(x, y);
        const std::int32_t id = l.labels(x, y);
        if (v < min_level) {
          ASSERT_EQ(id, 0);
          continue;
        }
        if (id == 0) {
          ++unlabelled;
          const int nx[4] = {x - 1, x + 1, x, x};
          const int ny[4] = {y, y, y - 1, y + 1};
          for (int k = 0; k < 4; ++k) {
            if (in.view().contains(nx[k], ny[k]) && in(nx[k], ny[k]) == v) {
              ASSERT_EQ(l.labels(nx[k], ny[k]), 0);
            }
          }
          continue;
        }
        ASSERT_TRUE(by_label.count(id));
        ASSERT_EQ(by_label[id]->level, v);
        ++counts[id];
        auto [it, fresh] = boxes.try_emplace(id, std::array{x, x, y, y});
        if (!fresh) {
          auto& b = it->second;
          b = {std::min(b[0], x), std::max(b[1], x), std::min(b[2], y), std::max(b[3], y)};
        }
      }
    }
    EXPECT_EQ(unlabelled, stats.pixels_unlabelled);
    for (const auto& o : l.objects) {
      EXPECT_EQ(counts[o.label], o.pixel_count);
      EXPECT_EQ(boxes[o.label], (std::array{o.min_x, o.max_x, o.min_y, o.max_y}));
    }
  }
}

}  // namespace
}  // namespace stereomap::vision

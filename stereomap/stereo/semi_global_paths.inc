// The row loops of the semi-global matcher's path aggregation, included by semi_global.cpp once
// per instruction set, inside a namespace that defines
//   template <SumMode kSum> std::uint16_t path_step(c, prev, prev_min, p1, p2, cur, sum, base, n)
// (one path step for all n levels of a pixel; see semi_global.cpp). Not a header: it has no
// include guard, and it uses PathRow, SumMode and kPad from the including file.

// One row of the paths of one pass: kPaths vertical or diagonal paths, whose predecessors are in
// the previous row, and with kHorizontal the row's horizontal path in direction r.dir. The row's
// pixels are visited in that direction, so that each pixel's horizontal predecessor is done; a
// pixel whose predecessor is outside starts the path. All paths of a pixel are stepped together
// (path_steps), so that its cost vector is read and its sum vector written once.
template <SumMode kSum, int kPaths, bool kHorizontal>
[[gnu::always_inline]] inline void path_row(const PathRow& r) {
  constexpr int kAll = kPaths + (kHorizontal ? 1 : 0);
  const auto p1 = static_cast<std::uint16_t>(r.p1);
  const int first = r.dir > 0 ? 0 : r.width - 1;
  // The horizontal path's previous and current vectors.
  const std::uint16_t* h_prev = r.zero;
  std::uint16_t h_min = 0;
  std::uint16_t* h_cur = r.horizontal[0] + 1;
  std::uint16_t* h_other = r.horizontal[1] + 1;
  for (int i = 0; i < r.width; ++i) {
    const int x = r.dir > 0 ? i : r.width - 1 - i;
    const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(x) * r.n;
    PathInput in[kAll];
    std::uint16_t mins[kAll];
    for (int k = 0; k < kPaths; ++k) {
      const int xp = x + r.dx[k];
      const bool fresh = r.img_prev == nullptr || xp < 0 || xp >= r.width;
      in[k].prev = fresh ? r.zero : r.prev[k] + static_cast<std::ptrdiff_t>(xp) * r.stride + 1;
      in[k].prev_min = fresh ? std::uint16_t{0} : r.prev_min[k][xp];
      in[k].p2 = r.p2_of_step[fresh ? 0 : std::abs(static_cast<int>(r.img[x]) - r.img_prev[xp])];
      in[k].cur = r.cur[k] + static_cast<std::ptrdiff_t>(x) * r.stride + 1;
    }
    if constexpr (kHorizontal) {
      in[kPaths].prev = h_prev;
      in[kPaths].prev_min = h_min;
      in[kPaths].p2 =
          r.p2_of_step[x == first ? 0 : std::abs(static_cast<int>(r.img[x]) - r.img[x - r.dir])];
      in[kPaths].cur = h_cur;
    }
    if constexpr (kSum == SumMode::kAddFrom) {
      // The other pass's sum comes from memory, not the cache: ask for a few pixels ahead.
      const std::uint16_t* ahead = r.base + at + 4 * r.dir * r.n;
      for (int k = 0; k < r.n; k += 32) __builtin_prefetch(ahead + k);
    }
    path_steps<kSum, kAll>(r.cost + at, in, p1, kSum == SumMode::kNone ? nullptr : r.sum + at,
                           kSum == SumMode::kAddFrom ? r.base + at : nullptr, r.n, mins);
    for (int k = 0; k < kPaths; ++k) r.cur_min[k][x] = mins[k];
    if constexpr (kHorizontal) {
      h_prev = h_cur;
      h_min = mins[kPaths];
      std::swap(h_cur, h_other);
    }
  }
}

#include "stereomap/mapping/grid.h"

#include <string>

namespace stereomap::mapping {

Status validate(const GridGeometry& g) {
  if (!(g.resolution_mm >= 10.0 && g.resolution_mm <= 1000.0)) {
    return Status::error("grid.resolution_mm = " + std::to_string(g.resolution_mm) +
                         ": must be in [10, 1000]");
  }
  return Status::ok();
}

Status check_map_span(const CellBox& box, int bytes_per_cell, std::string_view what) {
  const long long cells = static_cast<long long>(box.width()) * box.height();
  const std::string span = std::string(what) + ": the map would span " +
                           std::to_string(box.width()) + " x " + std::to_string(box.height()) +
                           " cells (" + std::to_string(cells) + "), more than the limit of ";
  if (cells > kMaxMapCells) {
    return Status::error(span + std::to_string(kMaxMapCells) + " cells (docs/formats.md#limits)");
  }
  if (cells * bytes_per_cell > kMaxMapBytes) {
    return Status::error(span + std::to_string(kMaxMapBytes >> 20) + " MiB at " +
                         std::to_string(bytes_per_cell) + " bytes a cell (docs/formats.md#limits)");
  }
  return Status::ok();
}

namespace {
std::size_t slot_of(std::uint64_t k, std::size_t mask) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  return static_cast<std::size_t>(k) & mask;
}
}  // namespace

CellSet::CellSet() : slots_(1024), mask_(1023) {}

void CellSet::clear() {
  size_ = 0;
  if (++generation_ == 0) {
    // After 2^32 clears the stamps would alias: start again from a clean table.
    for (Slot& s : slots_) s.stamp = 0;
    generation_ = 1;
  }
}

bool CellSet::insert(CellIndex c) {
  if (2 * (size_ + 1) > slots_.size()) grow();
  const std::uint64_t key = key_of(c);
  for (std::size_t i = slot_of(key, mask_);; i = (i + 1) & mask_) {
    Slot& s = slots_[i];
    if (s.stamp != generation_) {
      s.key = key;
      s.stamp = generation_;
      ++size_;
      return true;
    }
    if (s.key == key) return false;
  }
}

bool CellSet::contains(CellIndex c) const {
  const std::uint64_t key = key_of(c);
  for (std::size_t i = slot_of(key, mask_);; i = (i + 1) & mask_) {
    const Slot& s = slots_[i];
    if (s.stamp != generation_) return false;
    if (s.key == key) return true;
  }
}

void CellSet::grow() {
  std::vector<Slot> old = std::move(slots_);
  const std::uint32_t live = generation_;
  slots_.assign(old.size() * 2, Slot{});
  mask_ = slots_.size() - 1;
  generation_ = 1;
  for (const Slot& s : old) {
    if (s.stamp != live) continue;
    for (std::size_t i = slot_of(s.key, mask_);; i = (i + 1) & mask_) {
      if (slots_[i].stamp != generation_) {
        slots_[i] = {s.key, generation_};
        break;
      }
    }
  }
}

}  // namespace stereomap::mapping

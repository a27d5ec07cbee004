#pragma once

namespace percas {

// A pixel rectangle in the frame's images: x, y of the top-left corner.
struct Roi {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;

  bool empty() const noexcept { return width <= 0 || height <= 0; }
  bool operator==(const Roi& other) const = default;
};

}  // namespace percas

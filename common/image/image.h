// An 8-bit RGB image and PNG output (stb_image_write).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::image {

using Rgb = std::array<uint8_t, 3>;

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // row-major, 3 bytes a pixel

  Image() = default;
  Image(int w, int h, Rgb fill = {0, 0, 0});
  uint8_t* At(int x, int y) { return &pixels[(static_cast<size_t>(y) * width + x) * 3]; }
  const uint8_t* At(int x, int y) const { return &pixels[(static_cast<size_t>(y) * width + x) * 3]; }
  // Copies `src` with its top-left corner at (x0, y0), clipped.
  void Blit(const Image& src, int x0, int y0);
};

core::Status WritePng(const std::string& path, const Image& img);

// Depth in [0, 1] to a grey image (near = dark, far = bright).
Image DepthToImage(const float* depth, int width, int height);

}  // namespace law::image

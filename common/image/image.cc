#include "common/image/image.h"

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>

namespace law::image {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), pixels(static_cast<size_t>(w) * h * 3) {
  for (size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = fill[0];
    pixels[i + 1] = fill[1];
    pixels[i + 2] = fill[2];
  }
}

void Image::Blit(const Image& src, int x0, int y0) {
  for (int y = 0; y < src.height; ++y) {
    int ty = y0 + y;
    if (ty < 0 || ty >= height) continue;
    for (int x = 0; x < src.width; ++x) {
      int tx = x0 + x;
      if (tx < 0 || tx >= width) continue;
      std::copy_n(src.At(x, y), 3, At(tx, ty));
    }
  }
}

core::Status WritePng(const std::string& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0)
    return core::Status::InvalidArgument("cannot write empty image {}x{} to '{}'", img.width, img.height, path);
  if (!stbi_write_png(path.c_str(), img.width, img.height, 3, img.pixels.data(), img.width * 3))
    return core::Status::IoError("cannot write PNG '{}'", path);
  return core::Status::Ok();
}

Image DepthToImage(const float* depth, int width, int height) {
  Image img(width, height);
  for (int i = 0; i < width * height; ++i) {
    float d = std::clamp(depth[i], 0.0f, 1.0f);
    auto v = static_cast<uint8_t>(std::lround(d * 255.0f));
    img.pixels[i * 3] = img.pixels[i * 3 + 1] = img.pixels[i * 3 + 2] = v;
  }
  return img;
}

}  // namespace law::image

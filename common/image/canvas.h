// A 2-D drawing surface over an Image with a world-to-pixel transform, for
// top-down maps: filled polygons, lines, discs and text (stb_truetype with the
// DejaVu Sans font from Debian's fonts-dejavu-core).
#pragma once

#include <string>
#include <vector>

#include "common/image/image.h"

namespace law::image {

struct Point2 {
  float x = 0;
  float y = 0;
};

class Canvas {
 public:
  // Pixel coordinates: (0,0) is the top-left corner.
  Canvas(int width, int height, Rgb background);

  Image& image() { return img_; }
  const Image& image() const { return img_; }

  void FillPolygon(const std::vector<Point2>& pts, Rgb color, float alpha = 1.0f);
  void Line(Point2 a, Point2 b, float thickness, Rgb color);
  void Polyline(const std::vector<Point2>& pts, float thickness, Rgb color);
  void Disc(Point2 c, float radius, Rgb color);
  // Text with its top-left corner at `p`, `size` pixels high. Returns false if no
  // font could be loaded (the text is then not drawn).
  bool Text(Point2 p, const std::string& text, float size, Rgb color);
  // Width in pixels that Text would take.
  float TextWidth(const std::string& text, float size);

 private:
  void Blend(int x, int y, Rgb c, float alpha);
  Image img_;
};

}  // namespace law::image

#include "common/image/canvas.h"

#include <stb_truetype.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <mutex>

namespace law::image {
namespace {

struct Font {
  std::vector<unsigned char> data;
  stbtt_fontinfo info{};
  bool ok = false;
};

const Font& LoadFont() {
  static Font font;
  static std::once_flag once;
  std::call_once(once, [] {
    for (const char* path :
         {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"}) {
      std::ifstream in(path, std::ios::binary);
      if (!in) continue;
      font.data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (stbtt_InitFont(&font.info, font.data.data(), 0)) {
        font.ok = true;
        return;
      }
    }
  });
  return font;
}

}  // namespace

Canvas::Canvas(int width, int height, Rgb background) : img_(width, height, background) {}

void Canvas::Blend(int x, int y, Rgb c, float alpha) {
  if (x < 0 || y < 0 || x >= img_.width || y >= img_.height) return;
  uint8_t* p = img_.At(x, y);
  for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround(p[k] * (1.0f - alpha) + c[k] * alpha));
}

void Canvas::FillPolygon(const std::vector<Point2>& pts, Rgb color, float alpha) {
  if (pts.size() < 3) return;
  float ymin = pts[0].y, ymax = pts[0].y;
  for (const auto& p : pts) {
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  int y0 = std::max(0, static_cast<int>(std::floor(ymin)));
  int y1 = std::min(img_.height - 1, static_cast<int>(std::ceil(ymax)));
  std::vector<float> xs;
  for (int y = y0; y <= y1; ++y) {
    float sy = y + 0.5f;
    xs.clear();
    for (size_t i = 0; i < pts.size(); ++i) {
      const Point2& a = pts[i];
      const Point2& b = pts[(i + 1) % pts.size()];
      if ((a.y <= sy && b.y > sy) || (b.y <= sy && a.y > sy))
        xs.push_back(a.x + (sy - a.y) / (b.y - a.y) * (b.x - a.x));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t i = 0; i + 1 < xs.size(); i += 2) {
      int xa = std::max(0, static_cast<int>(std::lround(xs[i])));
      int xb = std::min(img_.width - 1, static_cast<int>(std::lround(xs[i + 1])) - 1);
      for (int x = xa; x <= xb; ++x) Blend(x, y, color, alpha);
    }
  }
}

void Canvas::Line(Point2 a, Point2 b, float thickness, Rgb color) {
  float dx = b.x - a.x, dy = b.y - a.y;
  float len = std::sqrt(dx * dx + dy * dy);
  float h = std::max(0.5f, thickness * 0.5f);
  if (len < 1e-6f) {
    Disc(a, h, color);
    return;
  }
  float nx = -dy / len * h, ny = dx / len * h;
  FillPolygon({{a.x + nx, a.y + ny}, {b.x + nx, b.y + ny}, {b.x - nx, b.y - ny}, {a.x - nx, a.y - ny}}, color);
}

void Canvas::Polyline(const std::vector<Point2>& pts, float thickness, Rgb color) {
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    Line(pts[i], pts[i + 1], thickness, color);
    if (thickness > 2.0f) Disc(pts[i + 1], thickness * 0.5f, color);
  }
}

void Canvas::Disc(Point2 c, float r, Rgb color) {
  int x0 = static_cast<int>(std::floor(c.x - r)), x1 = static_cast<int>(std::ceil(c.x + r));
  int y0 = static_cast<int>(std::floor(c.y - r)), y1 = static_cast<int>(std::ceil(c.y + r));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      float dx = x + 0.5f - c.x, dy = y + 0.5f - c.y;
      float d = std::sqrt(dx * dx + dy * dy);
      float cover = std::clamp(r + 0.5f - d, 0.0f, 1.0f);
      if (cover > 0) Blend(x, y, color, cover);
    }
}

float Canvas::TextWidth(const std::string& text, float size) {
  const Font& font = LoadFont();
  if (!font.ok) return 0;
  float scale = stbtt_ScaleForPixelHeight(&font.info, size);
  float w = 0;
  for (unsigned char ch : text) {
    int adv, lsb;
    stbtt_GetCodepointHMetrics(&font.info, ch, &adv, &lsb);
    w += adv * scale;
  }
  return w;
}

bool Canvas::Text(Point2 p, const std::string& text, float size, Rgb color) {
  const Font& font = LoadFont();
  if (!font.ok) return false;
  float scale = stbtt_ScaleForPixelHeight(&font.info, size);
  int ascent, descent, gap;
  stbtt_GetFontVMetrics(&font.info, &ascent, &descent, &gap);
  float baseline = p.y + ascent * scale;
  float x = p.x;
  for (unsigned char ch : text) {
    int adv, lsb;
    stbtt_GetCodepointHMetrics(&font.info, ch, &adv, &lsb);
    int w, h, xoff, yoff;
    unsigned char* bmp =
        stbtt_GetCodepointBitmapSubpixel(&font.info, scale, scale, x - std::floor(x), 0, ch, &w, &h, &xoff, &yoff);
    if (bmp) {
      int bx = static_cast<int>(std::floor(x)) + xoff;
      int by = static_cast<int>(std::lround(baseline)) + yoff;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
          if (bmp[j * w + i]) Blend(bx + i, by + j, color, bmp[j * w + i] / 255.0f);
      stbtt_FreeBitmap(bmp, nullptr);
    }
    x += adv * scale;
  }
  return true;
}

}  // namespace law::image

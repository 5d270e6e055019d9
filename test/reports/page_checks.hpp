#pragma once
// Checks of written report files shared by the report tests: PNG signature and size, SVG
// and the page parsed strictly as XML with libxml2, every link of the page resolving.

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xpath.h>

#include "zbar/reports/figures.hpp"

namespace zbar::test {

using zbar::reports::FigureOptions;

inline std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// PNG signature, then the IHDR chunk with width and height (big-endian).
inline void expect_png(const std::filesystem::path& p, int width, int height) {
  const std::string b = read_all(p);
  ASSERT_GE(b.size(), 33u) << p;
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
  EXPECT_EQ(b.substr(12, 4), "IHDR") << p;
  auto be32 = [&](size_t at) {
    return (static_cast<unsigned char>(b[at]) << 24) | (static_cast<unsigned char>(b[at + 1]) << 16) |
           (static_cast<unsigned char>(b[at + 2]) << 8) | static_cast<unsigned char>(b[at + 3]);
  };
  EXPECT_EQ(be32(16), static_cast<unsigned>(width)) << p;
  EXPECT_EQ(be32(20), static_cast<unsigned>(height)) << p;
}

struct XmlDoc {
  xmlDocPtr doc = nullptr;
  explicit XmlDoc(const std::string& text) {
    doc = xmlReadMemory(text.data(), static_cast<int>(text.size()), "in-memory.xml", nullptr, XML_PARSE_NONET);
  }
  ~XmlDoc() {
    if (doc) xmlFreeDoc(doc);
  }
  std::string root_name() const {
    const xmlNode* r = xmlDocGetRootElement(doc);
    return r ? reinterpret_cast<const char*>(r->name) : "";
  }
  std::vector<std::string> values(const char* xpath) const {
    std::vector<std::string> out;
    xmlXPathContextPtr ctx = xmlXPathNewContext(doc);
    xmlXPathObjectPtr obj = xmlXPathEvalExpression(reinterpret_cast<const xmlChar*>(xpath), ctx);
    if (obj && obj->nodesetval)
      for (int i = 0; i < obj->nodesetval->nodeNr; ++i) {
        xmlChar* v = xmlNodeGetContent(obj->nodesetval->nodeTab[i]);
        out.emplace_back(reinterpret_cast<const char*>(v));
        xmlFree(v);
      }
    xmlXPathFreeObject(obj);
    xmlXPathFreeContext(ctx);
    return out;
  }
};

inline void expect_svg(const std::filesystem::path& p) {
  const XmlDoc d(read_all(p));
  ASSERT_NE(d.doc, nullptr) << p << " does not parse as XML";
  EXPECT_EQ(d.root_name(), "svg") << p;
}

inline void expect_pdf(const std::filesystem::path& p) {
  const std::string b = read_all(p);
  ASSERT_GE(b.size(), 100u) << p;
  EXPECT_EQ(b.substr(0, 5), "%PDF-") << p;
  EXPECT_NE(b.find("%%EOF"), std::string::npos) << p;
}

inline void expect_figure_files(const std::filesystem::path& stem, const FigureOptions& o) {
  if (o.png) expect_png(stem.string() + ".png", o.width_px, o.height_px);
  if (o.svg) expect_svg(stem.string() + ".svg");
  if (o.pdf) expect_pdf(stem.string() + ".pdf");
}

// Parses the page as XML and checks that every relative link and image resolves to a
// file beside it and every #fragment to an element id.
inline void expect_page_links_resolve(const std::filesystem::path& dir) {
  const XmlDoc d(read_all(dir / "index.html"));
  ASSERT_NE(d.doc, nullptr) << "index.html does not parse as XML";
  EXPECT_EQ(d.root_name(), "html");
  const std::vector<std::string> ids = d.values("//@id");
  const std::set<std::string> id_set(ids.begin(), ids.end());
  EXPECT_EQ(id_set.size(), ids.size()) << "duplicate id";
  std::vector<std::string> links = d.values("//@href");
  for (const std::string& s : d.values("//@src")) links.push_back(s);
  EXPECT_FALSE(links.empty());
  for (const std::string& l : links) {
    ASSERT_EQ(l.find("://"), std::string::npos) << "external link " << l;
    if (l.rfind("#", 0) == 0) {
      EXPECT_TRUE(id_set.count(l.substr(1))) << "anchor " << l;
    } else {
      EXPECT_TRUE(std::filesystem::is_regular_file(dir / l)) << "missing file " << l;
    }
  }
}

}  // namespace zbar::test

#include "zbar/reports/page.hpp"

#include <algorithm>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "zbar/reports/io.hpp"
#include "zbar/reports/report_folder.hpp"

namespace zbar::reports {

namespace {

template <class T, class Visit>
void walk(const std::vector<Section>& sections, Visit&& visit) {
  for (const Section& s : sections) {
    for (const Block& b : s.blocks)
      if (const T* t = std::get_if<T>(&b)) visit(*t);
    walk<T>(s.subsections, visit);
  }
}

const char* kStyle = R"(
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; margin: 1.5em auto; max-width: 80em; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
p.subtitle { color: #555; margin-top: 0; }
h2 { border-bottom: 2px solid #1f77b4; padding-bottom: 0.2em; margin-top: 1.8em; }
h3 { margin-top: 1.5em; }
nav ul { columns: 2; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
caption { text-align: left; font-weight: bold; padding-bottom: 0.3em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; }
th { background: #eef3f8; }
td { text-align: right; font-variant-numeric: tabular-nums; }
td:first-child { text-align: left; }
tr:nth-child(even) td { background: #fafafa; }
p.note { font-size: 0.85em; color: #555; margin-top: 0; }
div.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0.5em 0; width: 30em; max-width: 100%; }
figure img { width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #333; }
)";

bool valid_stem(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

class HtmlWriter {
 public:
  explicit HtmlWriter(const FigureOptions& o) : options_(o) {}

  std::string page(const Page& p) {
    out_ += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n";
    out_ += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n";
    out_ += "<title>" + html_escape(p.title) + "</title>\n<style>" + std::string(kStyle) + "</style>\n</head>\n<body>\n";
    out_ += "<h1>" + html_escape(p.title) + "</h1>\n";
    if (!p.subtitle.empty()) out_ += "<p class=\"subtitle\">" + html_escape(p.subtitle) + "</p>\n";
    if (p.sections.size() > 1) {
      out_ += "<nav>\n<ul>\n";
      for (size_t i = 0; i < p.sections.size(); ++i)
        out_ += "<li><a href=\"#" + section_id({i}) + "\">" + html_escape(p.sections[i].heading) + "</a></li>\n";
      out_ += "</ul>\n</nav>\n";
    }
    for (size_t i = 0; i < p.sections.size(); ++i) section(p.sections[i], {i});
    out_ += "</body>\n</html>\n";
    return std::move(out_);
  }

 private:
  static std::string section_id(const std::vector<size_t>& path) {
    std::string id = "s";
    for (size_t i = 0; i < path.size(); ++i) {
      if (i > 0) id += '-';
      id += std::to_string(path[i] + 1);
    }
    return id;
  }

  void section(const Section& s, const std::vector<size_t>& path) {
    const std::string level = std::to_string(std::min<size_t>(path.size() + 1, 6));
    out_ += "<section id=\"" + section_id(path) + "\">\n<h" + level + ">" + html_escape(s.heading) + "</h" + level + ">\n";
    bool in_figures = false;
    for (const Block& b : s.blocks) {
      const bool is_figure = std::holds_alternative<Figure>(b);
      if (is_figure && !in_figures) out_ += "<div class=\"figures\">\n";
      if (!is_figure && in_figures) out_ += "</div>\n";
      in_figures = is_figure;
      std::visit([this](const auto& block) { this->block(block); }, b);
    }
    if (in_figures) out_ += "</div>\n";
    for (size_t i = 0; i < s.subsections.size(); ++i) {
      std::vector<size_t> sub = path;
      sub.push_back(i);
      section(s.subsections[i], sub);
    }
    out_ += "</section>\n";
  }

  void block(const Paragraph& p) { out_ += "<p>" + html_escape(p.text) + "</p>\n"; }

  void block(const Table& t) {
    out_ += "<table>\n";
    if (!t.caption.empty()) out_ += "<caption>" + html_escape(t.caption) + "</caption>\n";
    out_ += "<thead><tr>";
    for (const std::string& h : t.header) out_ += "<th>" + html_escape(h) + "</th>";
    out_ += "</tr></thead>\n<tbody>\n";
    for (size_t r = 0; r < t.rows.size(); ++r) {
      if (t.rows[r].size() != t.header.size())
        throw std::invalid_argument("table '" + t.caption + "': row " + std::to_string(r) + " has " + std::to_string(t.rows[r].size()) +
                                    " cells for " + std::to_string(t.header.size()) + " columns");
      out_ += "<tr>";
      for (const std::string& c : t.rows[r]) out_ += "<td>" + html_escape(c) + "</td>";
      out_ += "</tr>\n";
    }
    out_ += "</tbody>\n</table>\n";
    if (!t.note.empty()) out_ += "<p class=\"note\">" + html_escape(t.note) + "</p>\n";
  }

  void block(const Figure& f) {
    if (!valid_stem(f.stem)) throw std::invalid_argument("figure stem '" + f.stem + "' must be non-empty and use only A-Z a-z 0-9 _ -");
    if (!stems_.insert(f.stem).second) throw std::invalid_argument("figure stem '" + f.stem + "' appears twice on the page");
    const std::string base = std::string(kFigureDirectory) + "/" + f.stem;
    const std::vector<std::string> ext = options_.extensions();
    const std::string shown = html_escape(base + ext.front());
    // Wide rows of panels get a wider box, so their text stays as legible as a single plot's.
    char width[32];
    std::snprintf(width, sizeof width, "%.1fem", 30.0 * f.plot.relative_width);
    out_ += "<figure id=\"fig-" + f.stem + "\" style=\"width: " + width + "\">\n";
    out_ += "<a href=\"" + shown + "\"><img src=\"" + shown + "\" alt=\"" + html_escape(f.caption) + "\"/></a>\n";
    out_ += "<figcaption>" + html_escape(f.caption);
    for (const std::string& e : ext)
      out_ += " <a href=\"" + html_escape(base + e) + "\">" + html_escape(e.substr(1)) + "</a>";
    out_ += "</figcaption>\n</figure>\n";
  }

  const FigureOptions& options_;
  std::string out_;
  std::set<std::string> stems_;
};

}  // namespace

std::vector<const Table*> tables_of(const Page& page) {
  std::vector<const Table*> out;
  walk<Table>(page.sections, [&](const Table& t) { out.push_back(&t); });
  return out;
}

std::vector<const Figure*> figures_of(const Page& page) {
  std::vector<const Figure*> out;
  walk<Figure>(page.sections, [&](const Figure& f) { out.push_back(&f); });
  return out;
}

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string render_html(const Page& page, const FigureOptions& options) {
  options.validate();
  return HtmlWriter(options).page(page);
}

void write_page(const Page& page, const std::filesystem::path& dir, const FigureOptions& options) {
  namespace fs = std::filesystem;
  // Render the HTML first: it validates the stems before any figure is drawn.
  const std::string html = render_html(page, options);
  // Built aside and put in whole, so the folder never mixes two reports (report_folder.hpp).
  write_report_folder(dir, [&](const fs::path& staging) {
    fs::create_directories(staging / kFigureDirectory);
    std::vector<std::pair<const Plot*, fs::path>> plots;
    for (const Figure* f : figures_of(page)) plots.emplace_back(&f->plot, staging / kFigureDirectory / f->stem);
    render_plots(plots, options);
    write_file_atomically(staging / "index.html", html);
  });
}

}  // namespace zbar::reports

#pragma once
// A report page as data (sections of paragraphs, tables and figures) and its rendering
// to one offline HTML file with the figures as relative files beside it. Every piece of
// text is escaped on output; callers pass plain text.

#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "zbar/reports/figures.hpp"

namespace zbar::reports {

struct Paragraph {
  std::string text;
};

struct Table {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each as long as the header
  std::string note;  // shown under the table

  bool operator==(const Table&) const = default;
};

struct Figure {
  std::string stem;  // file name without extension, unique within the page ([A-Za-z0-9_-])
  std::string caption;
  Plot plot;
};

using Block = std::variant<Paragraph, Table, Figure>;

struct Section {
  std::string heading;
  std::vector<Block> blocks;
  std::vector<Section> subsections;
};

struct Page {
  std::string title;
  std::string subtitle;
  std::vector<Section> sections;
};

// Every table of the page, depth first, in page order.
std::vector<const Table*> tables_of(const Page& page);
// Every figure of the page, depth first, in page order.
std::vector<const Figure*> figures_of(const Page& page);

// &, <, >, " and ' as character references: safe in text and in quoted attributes.
std::string html_escape(std::string_view text);

// The subdirectory of the page's directory that holds its figures.
inline constexpr std::string_view kFigureDirectory = "figures";

// The page as one HTML5 document that is also well-formed XML, with an inline style
// sheet and no external resource except its own figures (figures/<stem>.png shown, the
// other formats linked). Throws std::invalid_argument for a bad stem, a duplicate stem or
// a table row whose length differs from its header's.
std::string render_html(const Page& page, const FigureOptions& options);

// Renders every figure to figures/ and writes index.html in a staging folder, then puts
// them in dir whole with write_report_folder (report_folder.hpp): dir holds the previous
// report or this one, never a mixture, and the previous report's figures this page has not
// are removed. Creates dir when absent. Throws as render_html and render_plot do.
void write_page(const Page& page, const std::filesystem::path& dir, const FigureOptions& options);

}  // namespace zbar::reports

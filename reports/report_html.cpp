#include "reports/report_html.h"

#include <string_view>

#include "reports/report_html_page.h"

namespace ks {

std::string report_html(const nlohmann::json& report) {
  // "</" never appears inside the script element that holds the data: a run name or a reason with
  // "</script>" in it would end the element there.
  std::string data = report.dump();
  for (std::size_t at = data.find("</"); at != std::string::npos; at = data.find("</", at + 3))
    data.replace(at, 2, "<\\/");
  constexpr std::string_view placeholder = "/*REPORT_DATA*/";
  std::string page(kReportHtmlPage);
  page.replace(page.find(placeholder), placeholder.size(), data);
  return page;
}

}  // namespace ks

#pragma once
// report.html: the report as a page to open in a browser, with no server and no network
// (reports/html/report.html, the page, with the report's JSON inside it): the runs table sortable and
// filterable by status and by every metric, each run's variant as its --set fields, the speed-against-
// error plots with the Pareto sets and labels that do not collide, each run's pictures and first kick one
// click away (linked relative to the page, as report.md links them).
#include <nlohmann/json.hpp>
#include <string>

namespace ks {

std::string report_html(const nlohmann::json& report);

}  // namespace ks

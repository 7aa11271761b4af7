#pragma once
// What a run reports of itself: the first kick of its event log as summary.json's `first_kick`, and the
// one-screen summary `kickscope run` prints from summary.json.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "probes/probe.h"

namespace ks {

// The log's first kick event ({step, time, severity, region, triggers, history, hallmark, message}), or
// null.
nlohmann::json first_kick_json(const EventLog& log);

std::string format_summary(const nlohmann::json& summary, const std::filesystem::path& out_dir);

}  // namespace ks

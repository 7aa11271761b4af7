#include "run/event_file.h"

#include <fmt/format.h>

#include <iterator>
#include <string>

#include "engine/core/json_input.h"
#include "io/io_error.h"

namespace ks {

EventFile::EventFile(const std::filesystem::path& file, std::optional<std::int64_t> last_step) : path_(file) {
  std::string text;
  if (last_step) {
    std::ifstream in(file, std::ios::binary);
    const std::string earlier{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    // Whole lines end in a newline; what follows the last one was cut short by a killed run.
    for (std::size_t at = 0, end; (end = earlier.find('\n', at)) != std::string::npos; at = end + 1) {
      const std::string line = earlier.substr(at, end - at);
      try {
        Event event =
            Event::from_json(parse_json(line, fmt::format("{} line {}", file.string(), kept_.size())));
        if (event.step > *last_step) break;
        kept_.push_back(std::move(event));
      } catch (const std::exception& error) {
        throw IoError(fmt::format("cannot continue {}: {}", file.string(), error.what()));
      }
      text += line + '\n';
    }
  }
  written_ = kept_.size();
  out_.open(file, std::ios::trunc);
  out_ << text;
  if (!out_) throw IoError("cannot write " + file.string());
}

void EventFile::write_new(const EventLog& log) {
  for (; written_ < log.size(); ++written_) out_ << log.events()[written_].to_json().dump() << '\n';
  out_.flush();
  if (!out_) throw IoError("cannot write " + path_.string());
}

}  // namespace ks

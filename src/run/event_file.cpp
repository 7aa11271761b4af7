#include "run/event_file.h"

#include <string>

#include "io/io_error.h"

namespace ks {

EventFile::EventFile(const std::filesystem::path& file, std::optional<std::int64_t> last_step) : path_(file) {
  std::string text;
  if (last_step) {
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
      Event event = Event::from_json(nlohmann::json::parse(line));
      if (event.step > *last_step) continue;
      kept_.push_back(std::move(event));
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

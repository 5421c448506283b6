#include "platform/replay/log_format.hpp"

#include "platform/replay/crc32c.hpp"

namespace sae::replay {

namespace {
struct RecordTypeName {
  RecordType type;
  const char* name;
};
// In RecordType's order.
constexpr RecordTypeName kRecordTypeNames[] = {
    {RecordType::build, "build"},
    {RecordType::config, "config"},
    {RecordType::mission, "mission"},
    {RecordType::devices, "devices"},
    {RecordType::run, "run"},
    {RecordType::clock_now, "clock_now"},
    {RecordType::clock_sleep, "clock_sleep"},
    {RecordType::imu_read, "imu_read"},
    {RecordType::odometry_read, "odometry_read"},
    {RecordType::depth_read, "depth_read"},
    {RecordType::stereo_read, "stereo_read"},
    {RecordType::bumper, "bumper"},
    {RecordType::command, "command"},
    {RecordType::tick_end, "tick_end"},
    {RecordType::dropped, "dropped"},
};
}  // namespace

const char* record_type_name(std::uint16_t type) {
  for (const RecordTypeName& known : kRecordTypeNames)
    if (static_cast<std::uint16_t>(known.type) == type) return known.name;
  return "unknown";
}

bool is_known_record_type(std::uint16_t type) {
  return std::string(record_type_name(type)) != "unknown";
}

namespace {

// Lists every field as "type name;" (optional parts included once).
struct SchemaVisitor {
  static constexpr bool kSchema = true;
  std::string out;
  void field(const char* type, const char* name) {
    out += type;
    out += ' ';
    out += name;
    out += ';';
  }
  void u8(const char* n, std::uint8_t&) { field("u8", n); }
  void u32(const char* n, std::uint32_t&) { field("u32", n); }
  void i32(const char* n, std::int32_t&) { field("i32", n); }
  void u64(const char* n, std::uint64_t&) { field("u64", n); }
  void i64(const char* n, std::int64_t&) { field("i64", n); }
  void f64(const char* n, double&) { field("f64", n); }
  void text(const char* n, std::string&) { field("u32+bytes", n); }
  void points(const char* n, std::vector<Point2>&) { field("u32+(f64 x,f64 y)*", n); }
  void floats(const char* n, std::vector<float>&, std::size_t) { field("u32+f32*", n); }
  void bytes(const char* n, std::vector<std::uint8_t>&, std::size_t) { field("u32+u8*", n); }
  void imu_samples(const char* n, hal::ImuSample*, std::uint32_t&, std::size_t) {
    out += "u32+(";
    hal::ImuSample sample;
    visit_imu_sample(*this, sample);
    out += ")* ";
    out += n;
    out += ';';
  }
};

template <class R>
void add(std::string& text, R record) {
  SchemaVisitor v;
  visit(v, record);
  text += std::to_string(static_cast<unsigned>(type_of(record)));
  text += ' ';
  text += record_type_name(static_cast<std::uint16_t>(type_of(record)));
  text += " {";
  text += v.out;
  text += "}\n";
}

std::string make_schema() {
  std::string text = "record: u16 type, u16 header check, u32 length, payload, u32 crc32c\n";
  hal::DepthFrame depth;
  hal::StereoFrame stereo;
  LogMetadata metadata;
  for_each_record(metadata, [&text](auto& record) { add(text, record); });
  add(text, ClockNowRecord{});
  add(text, ClockSleepRecord{});
  add(text, ImuReadRecord{});
  add(text, OdometryReadRecord{});
  add(text, DepthReadRecord{0, &depth});
  add(text, StereoReadRecord{0, &stereo});
  add(text, BumperRecord{});
  add(text, CommandRecord{});
  add(text, TickEndRecord{});
  add(text, DroppedRecord{});
  return text;
}

}  // namespace

const std::string& schema_text() {
  static const std::string text = make_schema();
  return text;
}

std::uint64_t schema_hash() {
  // Two CRCs (of the text and of its reverse) make 64 bits.
  const std::string& text = schema_text();
  const std::string reversed(text.rbegin(), text.rend());
  return (static_cast<std::uint64_t>(crc32c(text.data(), text.size())) << 32) |
         crc32c(reversed.data(), reversed.size());
}

void write_log_header(std::uint8_t (&out)[kLogHeaderBytes]) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(kLogMagic[i]);
  for (int i = 0; i < 4; ++i) out[8 + i] = static_cast<std::uint8_t>(kLogVersion >> (8 * i));
  const std::uint64_t hash = schema_hash();
  for (int i = 0; i < 8; ++i) out[12 + i] = static_cast<std::uint8_t>(hash >> (8 * i));
}

}  // namespace sae::replay

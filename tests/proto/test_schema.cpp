// The wire schema: field numbers are forever (checked against a committed list), and messages
// round-trip through the C++ code.
#include <catch2/catch.hpp>
#include <google/protobuf/descriptor.h>

#include <fstream>
#include <map>
#include <sstream>

#include "pendulum/v1/lli.pb.h"

namespace v1 = pendulum::v1;
namespace pb = google::protobuf;

namespace {
void collect(const pb::Descriptor* d, std::map<std::string, int>& out) {
  for (int i = 0; i < d->field_count(); ++i) out[d->field(i)->full_name()] = d->field(i)->number();
  for (int i = 0; i < d->nested_type_count(); ++i) collect(d->nested_type(i), out);
}
}  // namespace

TEST_CASE("proto: no field or enum value of pendulum.v1 (lli.proto) was renumbered or removed", "[proto]") {
  const pb::FileDescriptor* file = v1::Envelope::descriptor()->file();
  std::map<std::string, int> now;
  for (int i = 0; i < file->message_type_count(); ++i) collect(file->message_type(i), now);
  for (int i = 0; i < file->enum_type_count(); ++i) {
    const auto* e = file->enum_type(i);
    for (int j = 0; j < e->value_count(); ++j) now[e->value(j)->full_name()] = e->value(j)->number();
  }
  std::ifstream in(std::string(PENDULUM_SOURCE_ROOT) + "/tests/proto/lli_fields.txt");
  REQUIRE(in);
  int checked = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string name;
    int number;
    words >> name >> number;
    INFO(name);
    REQUIRE(now.count(name));
    CHECK(now[name] == number);
    ++checked;
  }
  // Everything in the schema is pinned: a new field must be added to the list deliberately.
  CHECK(checked == int(now.size()));
}

TEST_CASE("proto: an observation envelope round-trips and stays small", "[proto]") {
  v1::Envelope e;
  e.set_protocol_version(v1::PROTOCOL_VERSION_1);
  e.set_request_id(42);
  auto* o = e.mutable_observation();
  o->set_sequence(123456);
  o->set_timestamp_ns(1'700'000'000'000'000'000ULL);
  o->mutable_state()->set_theta(3.14);
  o->set_applied_voltage(-12.0);
  o->mutable_flags()->set_watchdog_fired(true);
  const std::string bytes = e.SerializeAsString();
  CHECK(bytes.size() < 80);
  v1::Envelope back;
  REQUIRE(back.ParseFromString(bytes));
  CHECK(back.observation().state().theta() == 3.14);
  CHECK(back.observation().flags().watchdog_fired());
  CHECK(back.request_id() == 42);
}

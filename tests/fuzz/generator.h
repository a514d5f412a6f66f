#ifndef D2DELTA_TESTS_FUZZ_GENERATOR_H_
#define D2DELTA_TESTS_FUZZ_GENERATOR_H_

// d2fuzz's request generator: random messages built from their
// descriptors, with plausible and hostile values (tests/fuzz/rpc_fuzz.cc).

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/match.h"

namespace d2delta::fuzz {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// Ids the fuzzer knows, so that some requests get past the first checks.
struct Known {
  std::string lease_id;
  std::vector<std::string> strings = {"home", "tray", "calibrationJobs/1",
                                      "taughtPoints/home", "workFrames/tray"};
};

class Generator {
 public:
  explicit Generator(uint64_t seed) : rng_(seed) {}

  void Fill(Message* m, const Known& known, int depth) {
    const Descriptor* d = m->GetDescriptor();
    const Reflection* r = m->GetReflection();
    for (int i = 0; i < d->field_count(); ++i) {
      const FieldDescriptor* f = d->field(i);
      // The lease is always sent (mostly the live one): otherwise nearly
      // every motion call stops at the lease check.
      // Sub-messages (the move, its target) more often than scalars.
      const double p =
          f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE ? 0.85 : 0.6;
      if (f->name() != "lease_id" && !Chance(p)) continue;
      if (f->is_repeated()) {
        const int n = Chance(0.03) ? Uniform(100, 3000) : Uniform(0, 4);
        for (int k = 0; k < n; ++k) Add(m, r, f, known, depth);
      } else {
        Set(m, r, f, known, depth);
      }
    }
  }

  bool Chance(double p) { return std::bernoulli_distribution(p)(rng_); }
  int Uniform(int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng_);
  }
  double Real(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }

  /// Replaces each scalar already set in `m` (in sub-messages too, but not
  /// the lease) by a random value of its kind with probability p: a valid
  /// request made a little wrong, hostile values included.
  void Mutate(Message* m, const Known& known, double p) {
    const Reflection* r = m->GetReflection();
    std::vector<const FieldDescriptor*> fields;
    r->ListFields(*m, &fields);
    for (const FieldDescriptor* f : fields) {
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        if (f->is_repeated()) {
          for (int k = 0; k < r->FieldSize(*m, f); ++k) {
            Mutate(r->MutableRepeatedMessage(m, f, k), known, p);
          }
        } else {
          Mutate(r->MutableMessage(m, f), known, p);
        }
      } else if (!f->is_repeated() && f->name() != "lease_id" && Chance(p)) {
        Set(m, r, f, known, kMaxDepth);
      }
    }
  }

 private:
  static constexpr int kMaxDepth = 5;

  double Double(const FieldDescriptor* f) {
    if (Chance(0.15)) {
      static constexpr double kHostile[] = {
          std::numeric_limits<double>::quiet_NaN(),
          std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity(),
          1e300,
          -1e300,
          std::numeric_limits<double>::denorm_min(),
          -0.0,
          std::numeric_limits<double>::max()};
      return kHostile[Uniform(0, 7)];
    }
    const std::string& n = f->name();
    if (absl::EndsWith(n, "_rad")) return Real(-2.0, 2.0);
    if (absl::StrContains(n, "x_mm")) return Real(-60.0, 60.0);
    if (absl::StrContains(n, "y_mm")) return Real(-220.0, -90.0);
    if (absl::StrContains(n, "_per_s")) return Real(-5.0, 300.0);
    if (absl::EndsWith(n, "_mm")) return Real(-5.0, 200.0);
    if (absl::StrContains(n, "percent")) return Real(-10.0, 120.0);
    return Real(-3.0, 3.0);
  }
  int64_t Integer() {
    static constexpr int64_t kValues[] = {0,
                                          1,
                                          -1,
                                          2,
                                          7,
                                          100000,
                                          std::numeric_limits<int32_t>::max(),
                                          std::numeric_limits<int32_t>::min()};
    return Chance(0.7) ? kValues[Uniform(0, 7)] : Uniform(-1000, 1000);
  }
  std::string String(const FieldDescriptor* f, const Known& known) {
    if (absl::StrContains(f->name(), "lease_id") && Chance(0.9)) {
      return known.lease_id;
    }
    // Mostly no frame or point: the robot frame, a plain target.
    if ((absl::StrContains(f->name(), "frame") ||
         absl::StrContains(f->name(), "point")) &&
        Chance(0.7)) {
      return "";
    }
    if (Chance(0.4)) {
      return known.strings[static_cast<size_t>(
          Uniform(0, static_cast<int>(known.strings.size()) - 1))];
    }
    if (Chance(0.05)) return std::string(Uniform(1000, 20000), 'x');
    std::string s;
    const int n = Uniform(0, 12);
    for (int i = 0; i < n; ++i) {
      s.push_back(Chance(0.9) ? static_cast<char>(Uniform('a', 'z'))
                              : static_cast<char>(Uniform(1, 255)));
    }
    return s;
  }
  int Enum(const FieldDescriptor* f) {
    const auto* e = f->enum_type();
    if (Chance(0.15)) return Uniform(-3, 40);  // unknown numbers too
    return e->value(Uniform(0, e->value_count() - 1))->number();
  }

  void Set(Message* m, const Reflection* r, const FieldDescriptor* f,
           const Known& known, int depth) {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        r->SetDouble(m, f, Double(f));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        r->SetFloat(m, f, static_cast<float>(Double(f)));
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        r->SetInt32(m, f, static_cast<int32_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        r->SetInt64(m, f, Integer());
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        r->SetUInt32(m, f, static_cast<uint32_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(m, f, static_cast<uint64_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_BOOL:
        r->SetBool(m, f, Chance(0.5));
        break;
      case FieldDescriptor::CPPTYPE_ENUM:
        r->SetEnumValue(m, f, Enum(f));
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        r->SetString(m, f, String(f, known));
        break;
      case FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth < kMaxDepth) {
          Fill(r->MutableMessage(m, f), known, depth + 1);
        }
        break;
    }
  }
  void Add(Message* m, const Reflection* r, const FieldDescriptor* f,
           const Known& known, int depth) {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        r->AddDouble(m, f, Double(f));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        r->AddFloat(m, f, static_cast<float>(Double(f)));
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        r->AddInt32(m, f, static_cast<int32_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        r->AddInt64(m, f, Integer());
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        r->AddUInt32(m, f, static_cast<uint32_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        r->AddUInt64(m, f, static_cast<uint64_t>(Integer()));
        break;
      case FieldDescriptor::CPPTYPE_BOOL:
        r->AddBool(m, f, Chance(0.5));
        break;
      case FieldDescriptor::CPPTYPE_ENUM:
        r->AddEnumValue(m, f, Enum(f));
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        r->AddString(m, f, String(f, known));
        break;
      case FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth < kMaxDepth) Fill(r->AddMessage(m, f), known, depth + 1);
        break;
    }
  }

  std::mt19937_64 rng_;
};

}  // namespace d2delta::fuzz

#endif  // D2DELTA_TESTS_FUZZ_GENERATOR_H_

#include "results/output.h"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "common/text.h"
#include "model/locked.h"

namespace recoil::results {

const std::vector<TimeseriesColumn>& timeseries_columns() {
  using S = const sim::Sample&;
  using D = const sim::Derived&;
  static const std::vector<TimeseriesColumn> columns{
      {"t", [](S s, D) { return s.t; }},          {"phi", [](S s, D) { return s.x[0]; }},
      {"x_r", [](S s, D) { return s.x[1]; }},     {"y_r", [](S s, D) { return s.x[2]; }},
      {"s", [](S s, D) { return s.x[3]; }},       {"x_s", [](S, D d) { return d.x_s; }},
      {"y_s", [](S, D d) { return d.y_s; }},      {"dphi", [](S s, D) { return s.x[4]; }},
      {"dx_r", [](S s, D) { return s.x[5]; }},    {"dy_r", [](S s, D) { return s.x[6]; }},
      {"ds", [](S s, D) { return s.x[7]; }},      {"F_h", [](S, D d) { return d.F_h; }},
      {"F_v", [](S, D d) { return d.F_v; }},      {"M_h", [](S, D d) { return d.M_h; }},
      {"P_s", [](S s, D) { return s.load.P_s; }}, {"Q", [](S s, D) { return s.load.Q; }},
  };
  return columns;
}

namespace {

Eigen::Vector2d barrel_at(const model::Params& p, const sim::Sample& s, const sim::BarrelSample& b) {
  model::Vec5 q;
  q << s.x[0], s.x[1], s.x[2], s.x[3], b.s_b;
  return model::barrel_position(p, q);
}

}  // namespace

const std::vector<BarrelColumn>& barrel_columns() {
  using P = const model::Params&;
  using S = const sim::Sample&;
  using B = const sim::BarrelSample&;
  static const std::vector<BarrelColumn> columns{
      {"s_b", [](P, S, B b) { return b.s_b; }},
      {"theta_b", [](P p, S, B b) { return model::cam(p.barrel, b.s_b).th; }},
      {"ds_b", [](P, S, B b) { return b.ds_b; }},
      {"x_b", [](P p, S s, B b) { return barrel_at(p, s, b)[0]; }},
      {"y_b", [](P p, S s, B b) { return barrel_at(p, s, b)[1]; }},
      {"lambda", [](P, S, B b) { return b.lambda; }},
      {"lock_state", [](P, S, B b) { return static_cast<double>(b.mode); }},
  };
  return columns;
}

void timeseries_row(const model::Params& p, const sim::Sample& s, double* out) {
  const auto d = sim::derive(p, s.x);
  for (const auto& c : timeseries_columns()) *out++ = c.get(s, d);
}

std::string timeseries_csv(const model::Params& p, const sim::Result& r) {
  std::string out;
  for (const auto& c : timeseries_columns()) (out += c.name) += ',';
  const bool barrel = r.barrel.size() == r.samples.size() && !r.barrel.empty();
  if (barrel)
    for (const auto& c : barrel_columns()) (out += c.name) += ',';
  (out += kModeColumn) += '\n';
  out.reserve(r.samples.size() * 200 + 100);
  // std::to_chars with a precision prints exactly as printf's %.10g, about 4x faster (the CSV of
  // a 16-shot run has 6.4 million numbers).
  char buf[1024];
  std::vector<double> row(timeseries_columns().size());
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const auto& s = r.samples[i];
    char* end = buf;
    timeseries_row(p, s, row.data());
    for (const double v : row) {
      end = std::to_chars(end, buf + sizeof buf, v, std::chars_format::general, 10).ptr;
      *end++ = ',';
    }
    if (barrel)
      for (const auto& c : barrel_columns()) {
        end = std::to_chars(end, buf + sizeof buf, c.get(p, s, r.barrel[i]), std::chars_format::general, 10).ptr;
        *end++ = ',';
      }
    *end++ = s.free ? '1' : '0';
    *end++ = '\n';
    out.append(buf, static_cast<size_t>(end - buf));
  }
  return out;
}

std::string timeseries_npy(const model::Params& p, const sim::Result& r) {
  static_assert(std::endian::native == std::endian::little, "the .npy writer stores native doubles as '<f8'");
  std::string descr = "[";
  for (const auto& c : timeseries_columns()) descr += "('" + std::string(c.name) + "', '<f8'), ";
  const bool barrel = r.barrel.size() == r.samples.size() && !r.barrel.empty();
  if (barrel)
    for (const auto& c : barrel_columns()) descr += "('" + std::string(c.name) + "', '<f8'), ";
  descr += "('" + std::string(kModeColumn) + "', '|i1'), ]";
  std::string header =
      "{'descr': " + descr + ", 'fortran_order': False, 'shape': (" + std::to_string(r.samples.size()) + ",), }";
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64
  // and ended by a newline.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  const size_t base = timeseries_columns().size();
  const size_t values = base + (barrel ? barrel_columns().size() : 0);
  const size_t record_size = values * sizeof(double) + 1;
  out.reserve(out.size() + r.samples.size() * record_size);
  std::vector<double> row(values);
  std::string record(record_size, '\0');
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const auto& s = r.samples[i];
    timeseries_row(p, s, row.data());
    if (barrel)
      for (size_t k = 0; k < barrel_columns().size(); ++k) row[base + k] = barrel_columns()[k].get(p, s, r.barrel[i]);
    std::memcpy(record.data(), row.data(), sizeof(double) * values);
    record[record_size - 1] = s.free ? 1 : 0;
    out += record;
  }
  return out;
}

namespace {

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return out + "\"";
}

std::string number_cell(std::optional<double> v) { return v && std::isfinite(*v) ? text::shortest(*v) : ""; }

}  // namespace

std::string sweep_csv(const std::vector<std::string>& keys, const std::vector<SweepRow>& rows) {
  std::string out;
  for (const auto& k : keys) out += k + ",";
  for (const auto& m : results::metric_table()) out += std::string(m.name) + ",";
  out += "drift,status,reason\n";
  for (const auto& p : rows) {
    for (double v : p.values) out += text::shortest(v) + ",";
    for (const auto& m : metric_table())
      out += (p.metrics ? number_cell(metric_value(p.metrics->run, m.name)) : "") + ",";
    out += (p.metrics ? number_cell(p.metrics->drift) : "") + ",";
    out += p.metrics ? "ok," : "failed," + csv_cell(p.reason);
    out += "\n";
  }
  return out;
}

nlohmann::ordered_json number_or_null(std::optional<double> v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

namespace {

nlohmann::ordered_json metrics_json(const Metrics& m) {
  nlohmann::ordered_json j;
  for (const auto& info : metric_table()) j[std::string(info.name)] = number_or_null(metric_value(m, info.name));
  return j;
}

}  // namespace

nlohmann::ordered_json limits_json(const std::vector<LimitCheck>& checks) {
  auto out = nlohmann::ordered_json::array();
  for (const auto& c : checks)
    out.push_back({{"metric", c.metric},
                   {"value", number_or_null(c.value)},
                   {"limit", c.limit},
                   {"kind", kind_name(c.kind)},
                   {"pass", c.pass}});
  return out;
}

nlohmann::ordered_json summary_json(const model::Params& p, const sim::Result& r, const RunMetrics& m,
                                    const nlohmann::ordered_json& meta, const Assessment* assessment) {
  nlohmann::ordered_json j;
  if (!meta.empty()) j["run"] = meta;
  if (assessment) {
    j["status"] = status_name(assessment->status);
    if (!assessment->error.empty()) {
      j["error"] = assessment->error;
      if (assessment->t_failure) {
        const auto& x = assessment->x_failure;
        j["failed_at"] = {{"t", *assessment->t_failure},
                          {"phi", x[0]},
                          {"x_r", x[1]},
                          {"y_r", x[2]},
                          {"s", x[3]},
                          {"dphi", x[4]},
                          {"dx_r", x[5]},
                          {"dy_r", x[6]},
                          {"ds", x[7]}};
      }
    }
    j["limits"] = limits_json(assessment->limits);
  }
  auto metrics = metrics_json(m.run);
  metrics["x_r_before_shot"] = m.x_r_before_shot;
  metrics["drift"] = m.drift;
  j["metrics"] = metrics;

  auto shots = nlohmann::ordered_json::array();
  for (size_t i = 0; i < m.shots.size(); ++i) {
    auto s = metrics_json(m.shots[i]);
    s["index"] = i;
    s["t_shot"] = r.shots[i].t_shot;
    s["x_r_before_shot"] = m.x_r_before_shot[i];
    if (const auto& g = r.shots[i].gas) {
      // breech.model = "ballistics": the shot's interior ballistics with the slide moving (SI).
      s["ballistics"] = {
          {"v_e", g->v_e},
          {"p_max", g->peak.p},
          {"p_b_max", g->peak.p_b},
          {"p_s_max", g->peak.p_s},
          {"t_m", g->t_m - r.shots[i].t_shot},
          {"l_m", g->l_m},
          {"psi_e", g->psi_e},
          {"p_b_e", g->at_exit.p_b},
          {"t_burnout",
           number_or_null(g->t_burnout ? std::optional<double>(*g->t_burnout - r.shots[i].t_shot) : std::nullopt)},
          {"s_e", g->s_e},
          {"W_s_e", g->W_s_e},
          {"impulse", g->impulse},
          {"after_effect_b", g->after.b}};
    }
    if (const auto& b = r.shots[i].barrel) {
      // pistol.action = "short_recoil": the barrel's events (times since the shot) and the lock load.
      const double t0 = r.shots[i].t_shot;
      auto since = [t0](std::optional<double> t) {
        return number_or_null(t ? std::optional<double>(*t - t0) : std::nullopt);
      };
      s["barrel"] = {{"t_unlock", since(b->t_unlock)},
                     {"v_unlock", b->v_unlock},
                     {"t_separation", since(b->t_separation)},
                     {"s_b_separation", b->s_b_separation},
                     {"t_stop", since(b->t_stop)},
                     {"v_stop", b->v_stop},
                     {"t_catch", since(b->t_catch)},
                     {"t_pickup", since(b->t_pickup)},
                     {"t_relock", since(b->t_relock)},
                     {"lambda_min", b->lambda_min},
                     {"lambda_max", b->lambda_max}};
    }
    shots.push_back(s);
  }
  j["shots"] = shots;

  auto events = nlohmann::ordered_json::array();
  for (const auto& e : r.events) events.push_back({{"type", model::name(e.type)}, {"t", e.t}, {"shot", e.shot}});
  j["events"] = events;

  j["solver"] = {{"method", "dopri5 (Boost.Odeint), dense output, event location (toms748)"},
                 {"steps", r.stats.steps},
                 {"rejected_steps", r.stats.rejected},
                 {"rhs_evaluations", r.stats.rhs_evaluations},
                 {"rtol", r.stats.rtol},
                 {"atol", r.stats.atol},
                 {"wall_time_s", r.stats.wall_time_s}};

  if (!r.ledger.empty()) {
    const auto& last = r.ledger.back();
    const auto& L = last.ledger;
    double worst = 0.0;
    for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
    const double scale = std::max(1e-300, std::abs(L.work_breech));
    j["energy"] = {{"kinetic_final", L.kinetic},
                   {"potential_change", L.potential - r.ledger.front().ledger.potential},
                   {"work_breech", L.work_breech},
                   {"work_bore", L.work_bore},
                   {"work_effects", L.work_extra},
                   {"dissipated_hand_x", L.diss_hand_x},
                   {"dissipated_hand_y", L.diss_hand_y},
                   {"dissipated_hand_phi", L.diss_hand_phi},
                   {"dissipated_backstop", L.diss_backstop},
                   {"dissipated_front_zone", L.diss_front},
                   {"lost_in_lock_up", L.loss_lock},
                   {"residual_final", last.residual},
                   {"residual_max_abs", worst},
                   {"residual_relative", worst / scale}};
    if (!r.barrel.empty() || (!r.shots.empty() && r.shots.front().barrel)) {
      j["energy"]["dissipated_cam"] = L.diss_cam;
      j["energy"]["dissipated_barrel_stop"] = L.diss_stop;
      j["energy"]["lost_in_barrel_impacts"] = L.loss_barrel;
    }
  }
  (void)p;
  return j;
}

}  // namespace recoil::results

// The blueprint families. Conventions: millimetres, z up, every blueprint resting on z = 0 (the
// planner's table), all axes aligned with the world axes so that the planner's straight sweeps
// along world and inertia axes are the removals a fitter would make. Radial clearances `c` and
// axial gaps `g` are small but positive everywhere, chosen per blueprint relative to its size
// (docs/architecture.md, "The generator", says why); fasteners have no threads.
#include "assemble/generate/families.h"

#include <fmt/format.h>

#include <BRepBndLib.hxx>
#include <Bnd_Box.hxx>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace assemble::generate::internal {
namespace {

using cad::Profile;
using cad::Solid;
using cad::Vec2;
using cad::Vec3;

constexpr double kPi = 3.14159265358979323846;

// Random choices of one blueprint, with its fit: radial clearance c and axial gap g.
struct Ctx {
  Rng& rng;
  double c = 0.4;
  double g = 0.2;

  double U(double lo, double hi) { return rng.Uniform(lo, hi); }
  int I(int lo, int hi) {
    return hi <= lo ? lo : lo + static_cast<int>(rng.UniformIndex(hi - lo + 1));
  }
  bool Chance(double p) { return rng.Uniform() < p; }
  double Pick(std::initializer_list<double> values) {
    return values.begin()[rng.UniformIndex(values.size())];
  }
  // The fit of a blueprint whose overall size (bounding-box diagonal) is about `size` mm. The
  // planner's penetration tolerance is 2e-4 of the assembly diagonal or half an SDF voxel
  // (part diagonal / 256 / 2), and its SDFs blur faces and edges by a fraction of a voxel; gaps of
  // half a voxel made straight sweeps fail where pushes then slid through (a slider in its
  // channel), so every clearance and gap is about 1.3 voxels of the largest part.
  void SetFit(Module& m, double size) {
    c = std::max(0.3, U(5.0e-3, 6.0e-3) * size);
    g = c;
    m.Param("clearance", c);
    m.Param("gap", g);
  }
};

std::vector<Vec2> Rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// --- Fasteners and turned parts (revolved about local z, then placed) -------------------------

// A bolt or cap screw: shank of diameter d from its tip (local h = 0) up `shank` long, then a
// round head of diameter head_d and height head_h; small chamfers. Placed with its tip at `tip`
// and the head towards `axis`.
Solid Bolt(double d, double shank, double head_d, double head_h, const Vec3& tip,
           const Vec3& axis) {
  const double r = 0.5 * d, R = 0.5 * head_d, ch = std::min(0.1 * d, 0.6);
  const std::vector<Vec2> profile = {{0, 0},
                                     {r - ch, 0},
                                     {r, ch},
                                     {r, shank},
                                     {R, shank},
                                     {R, shank + head_h - ch},
                                     {R - ch, shank + head_h},
                                     {0, shank + head_h}};
  return cad::Placed(cad::Revolve(profile), tip, axis);
}

// A ring (washer, bearing, spacer, tube) from h = 0 to `length` along `axis` starting at `base`.
Solid Ring(double r_in, double r_out, double length, const Vec3& base, const Vec3& axis) {
  return cad::Placed(cad::Revolve({{r_in, 0}, {r_out, 0}, {r_out, length}, {r_in, length}}), base,
                     axis);
}

// A plain round pin with chamfered ends.
Solid Pin(double r, double length, const Vec3& base, const Vec3& axis) {
  const double ch = std::min(0.15 * r, 0.5);
  return cad::Placed(
      cad::Revolve({{0, 0}, {r - ch, 0}, {r, ch}, {r, length - ch}, {r - ch, length}, {0, length}}),
      base, axis);
}

// Hexagon nut (width across flats s, height m) with a plain bore, along z from z0.
Solid Nut(double s, double m, double bore_r, const Vec3& base) {
  Profile p;
  p.outer = cad::Hexagon(s);
  p.circle_holes.push_back({Vec2::Zero(), bore_r});
  return cad::Translated(cad::PrismZ(p, 0, m), base);
}

// A spur-like gear blank profile: z straight-flanked teeth (20° flank slope, tooth 0.4 of the
// pitch thick on the pitch circle, addendum m, dedendum 1.25 m), tooth 0 centred at angle phase.
std::vector<Vec2> GearOutline(double module, int teeth, double phase) {
  const double rp = 0.5 * module * teeth, ra = rp + module, rf = rp - 1.25 * module;
  const double half_pitch_width = 0.2 * kPi * module, slope = std::tan(20.0 * kPi / 180);
  const double wa = half_pitch_width - slope * module,
               wf = half_pitch_width + slope * 1.25 * module;
  std::vector<Vec2> points;
  for (int k = 0; k < teeth; ++k) {
    const double t = phase + 2 * kPi * k / teeth;
    for (const auto& [r, w] : {std::pair{rf, -wf}, {ra, -wa}, {ra, wa}, {rf, wf}}) {
      const double a = t + w / r;
      points.emplace_back(r * std::cos(a), r * std::sin(a));
    }
  }
  return points;
}

Solid Gear(double module, int teeth, double phase, double bore_r, double width) {
  Profile p;
  p.outer = GearOutline(module, teeth, phase);
  p.circle_holes.push_back({Vec2::Zero(), bore_r});
  return cad::PrismZ(p, 0, width);
}

// Circles in the plane that must stay apart by `margin`: a layout check.
struct Circle {
  Vec2 centre;
  double radius;
};
bool Apart(const std::vector<Circle>& circles, double margin) {
  for (std::size_t i = 0; i < circles.size(); ++i) {
    for (std::size_t j = i + 1; j < circles.size(); ++j) {
      if ((circles[i].centre - circles[j].centre).norm() <
          circles[i].radius + circles[j].radius + margin) {
        return false;
      }
    }
  }
  return true;
}

std::string Id(const char* stem, int k) { return fmt::format("{}{}", stem, k + 1); }

// --- plates: a base, stacked plates, dowel pins, bolt stacks ----------------------------------
//
// Two styles. T-slot: bolt heads slide into a T-slot of the base (from its open end), the shank
// goes up through the plates, then washer and nut: bolt < plates < washer < nut. Captive: hex
// nuts sit in pockets of the base under the plates, bolts come from above through a washer:
// nut < lowest plate, washer < bolt, plates < bolt. Dowel pins go through every plate into
// blind holes of the base.
Module Plates(Ctx& x, int max_parts) {
  Module m;
  const bool tslot = x.Chance(0.5);
  m.variant = tslot ? "t-slot" : "captive-nut";
  const double d = x.Pick({6, 8, 10, 12});
  double L = x.U(90, 170), W = x.U(60, 110);
  const int n_plates = x.I(1, std::clamp(max_parts - 1, 1, 3));
  int budget = max_parts - 1 - n_plates;
  const int n_bolts = x.I(budget >= 3 ? 1 : 0, std::clamp(budget / 3, 0, 4));
  budget -= 3 * n_bolts;
  const int n_pins = x.I(0, std::clamp(budget, 0, 2));
  std::vector<double> t_plate(n_plates);
  for (double& t : t_plate) t = std::clamp(x.U(0.6, 1.2) * d, 5.0, 12.0);
  double stack = 0;
  for (double t : t_plate) stack += t;
  x.SetFit(m, std::hypot(L, W, 25 + stack));
  const double c = x.c, g = x.g;

  const double head_d = 1.6 * d, head_h = 0.7 * d;
  // Thin parts are at least 2.5 mm thick: the push simulator let a plate pass a 1.5 mm washer
  // (docs/architecture.md, the generator).
  const double washer_r = 1.0 * d, washer_t = std::max(2.5, 0.25 * d);
  const double nut_s = 1.6 * d, nut_m = 0.8 * d;
  const double pin_r = 0.5 * x.Pick({5, 6, 8});
  const double shrink = x.U(0, 6);  // plates are this much smaller than the base on each side

  // Base thickness and the cut that holds the bolt heads or the nuts.
  const double lip = std::max(4.0, 0.6 * d), cavity_h = head_h + 2 * g, cavity_w = head_d + 2 * c;
  const double neck_w = d + 2 * c, floor = std::max(5.0, 0.5 * d);
  const double pocket_depth = nut_m + 2 * g, tip_hole = 0.8 * d;
  double T = x.U(14, 24);
  T = std::max(T, tslot ? lip + cavity_h + floor : pocket_depth + tip_hole + 4);
  const double pin_hole = std::max(8.0, 3 * pin_r);
  T = std::max(T, pin_hole + 4);

  // Layout: bolts on one or two rows (T-slots run along x through those rows), pins on the edges.
  const int rows = n_bolts >= 3 ? 2 : 1;
  const double bolt_keep = tslot ? 0.5 * cavity_w : 0.5 * nut_s / std::cos(kPi / 6) + c;
  std::vector<Vec2> bolts, pins;
  for (int attempt = 0;; ++attempt) {
    if (attempt > 40) throw std::runtime_error("plates: no layout");
    bolts.clear();
    pins.clear();
    const double row_y = rows == 2 ? 0.25 * W : 0;
    const int per_row[2] = {rows == 1 ? n_bolts : (n_bolts + 1) / 2, rows == 1 ? 0 : n_bolts / 2};
    for (int r = 0; r < rows; ++r) {
      const double y = r == 0 ? row_y : -row_y;
      for (int k = 0; k < per_row[r]; ++k) {
        const double x_pos = per_row[r] == 1 ? 0 : -0.28 * L + 0.56 * L * k / (per_row[r] - 1);
        bolts.emplace_back(x_pos, y);
      }
    }
    const double px = 0.5 * L - shrink - pin_r - c - 6, py = 0.5 * W - shrink - pin_r - c - 6;
    for (int k = 0; k < n_pins; ++k) pins.emplace_back(k == 0 ? -px : px, k == 0 ? py : -py);
    std::vector<Circle> circles;
    for (const Vec2& b : bolts) circles.push_back({b, std::max(bolt_keep, washer_r + c)});
    for (const Vec2& p : pins) circles.push_back({p, pin_r + c});
    bool ok = Apart(circles, 4);
    // T-slots run the full length: pins must clear every slot's cavity.
    if (tslot) {
      for (const Vec2& p : pins) {
        for (const Vec2& b : bolts)
          ok = ok && std::abs(p.y() - b.y()) > 0.5 * cavity_w + pin_r + c + 3;
      }
    }
    if (ok) break;
    L *= 1.08;
    W *= 1.08;
  }
  m.Param("base_length", L);
  m.Param("base_width", W);
  m.Param("base_thickness", T);
  m.Param("plates", n_plates);
  m.Param("bolts", n_bolts);
  m.Param("pins", n_pins);
  m.Param("bolt_diameter", d);
  m.Param("pin_diameter", 2 * pin_r);

  // Base.
  std::vector<Solid> cuts;
  if (tslot) {
    std::vector<double> slot_ys;
    for (const Vec2& b : bolts) {
      if (std::find(slot_ys.begin(), slot_ys.end(), b.y()) == slot_ys.end())
        slot_ys.push_back(b.y());
    }
    for (double y : slot_ys) {
      const double z_cf = T - lip - cavity_h;
      cuts.push_back(cad::Box({-L, y - 0.5 * cavity_w, z_cf}, {L, y + 0.5 * cavity_w, T - lip}));
      cuts.push_back(cad::Box({-L, y - 0.5 * neck_w, T - lip - 0.5}, {L, y + 0.5 * neck_w, T + 1}));
    }
  } else {
    for (const Vec2& b : bolts) {
      Profile hex;
      hex.outer = cad::Hexagon(nut_s + 2 * c);
      cuts.push_back(
          cad::Translated(cad::PrismZ(hex, 0, pocket_depth + 1), {b.x(), b.y(), T - pocket_depth}));
      cuts.push_back(cad::Cylinder({b.x(), b.y(), T - pocket_depth - tip_hole}, Vec3::UnitZ(),
                                   0.5 * d + c, tip_hole + 0.5));
    }
  }
  for (const Vec2& p : pins) {
    cuts.push_back(
        cad::Cylinder({p.x(), p.y(), T - pin_hole}, Vec3::UnitZ(), pin_r + c, pin_hole + 1));
  }
  m.Add("base", "base", cad::Cut(cad::Box({-0.5 * L, -0.5 * W, 0}, {0.5 * L, 0.5 * W, T}), cuts));

  // Plates.
  std::vector<std::string> plate_ids;
  double z = T;
  for (int k = 0; k < n_plates; ++k) {
    Profile p;
    p.outer = Rect(-0.5 * L + shrink, -0.5 * W + shrink, 0.5 * L - shrink, 0.5 * W - shrink);
    for (const Vec2& b : bolts) p.circle_holes.push_back({b, 0.5 * d + c});
    for (const Vec2& q : pins) p.circle_holes.push_back({q, pin_r + c});
    plate_ids.push_back(Id("plate", k));
    m.Add(plate_ids.back(), "plate", cad::PrismZ(p, z + g, t_plate[k]));
    z += g + t_plate[k];
  }
  const double z_top = z;
  for (int k = 0; k + 1 < n_plates && n_bolts > 0 && tslot; ++k) {
    m.Before(plate_ids[k], plate_ids[k + 1],
             "the upper plate holds it down and the bolts hold it sideways");
  }

  // Bolt stacks.
  for (int k = 0; k < n_bolts; ++k) {
    const Vec2& b = bolts[k];
    const std::string bolt = Id("bolt", k), washer = Id("washer", k), nut = Id("nut", k);
    if (tslot) {
      const double z_head = T - lip - cavity_h + g;  // head bottom
      const double z_washer = z_top + g, z_nut = z_washer + washer_t + g;
      const double z_tip = z_nut + nut_m + 0.3 * d;
      m.Add(
          bolt, "bolt",
          Bolt(d, z_tip - z_head - head_h, head_d, head_h, {b.x(), b.y(), z_tip}, -Vec3::UnitZ()));
      m.Add(washer, "washer",
            Ring(0.5 * d + c, washer_r, washer_t, {b.x(), b.y(), z_washer}, Vec3::UnitZ()));
      m.Add(nut, "nut", Nut(nut_s, nut_m, 0.5 * d + c, {b.x(), b.y(), z_nut}));
      for (const std::string& plate : plate_ids)
        m.Before(bolt, plate, "its shank goes through the plate, its head is in the T-slot");
      m.Before(plate_ids.back(), washer, "the washer sits on the plate around the bolt");
      m.Before(washer, nut, "the nut sits on the washer");
    } else {
      const double z_nut = T - g - nut_m;
      const double z_washer = z_top + g, z_head = z_washer + washer_t + g;
      const double z_tip = T - pocket_depth - tip_hole + g;
      m.Add(bolt, "bolt",
            Bolt(d, z_head - z_tip, head_d, head_h, {b.x(), b.y(), z_tip}, Vec3::UnitZ()));
      m.Add(washer, "washer",
            Ring(0.5 * d + c, washer_r, washer_t, {b.x(), b.y(), z_washer}, Vec3::UnitZ()));
      m.Add(nut, "nut", Nut(nut_s, nut_m, 0.5 * d + c, {b.x(), b.y(), z_nut}));
      m.Before(nut, plate_ids.front(), "the captive nut sits in its pocket under the plate");
      m.Before(washer, bolt, "the washer sits under the bolt head");
      for (const std::string& plate : plate_ids)
        m.Before(plate, bolt, "the bolt goes through the plate");
    }
  }
  for (int k = 0; k < n_pins; ++k) {
    const Vec2& p = pins[k];
    const double z0 = T - pin_hole + g;
    m.Add(Id("pin", k), "pin",
          Pin(pin_r, z_top + x.U(0.2, 0.8) * pin_r * 2 - z0, {p.x(), p.y(), z0}, Vec3::UnitZ()));
  }
  return m;
}

// --- shaft: a belt-drive unit ------------------------------------------------------------------
//
// Housing (base and two uprights, one solid), a stepped shaft along x in two bearings; the
// bearings sit in stepped seats of the uprights under retaining caps held by screws; on the
// overhanging end a spacer, a pulley (or gear) and an end washer with its screw.
Module Shaft(Ctx& x, int max_parts) {
  Module m;
  const bool gear = x.Chance(0.3);
  m.variant = gear ? "gear" : "pulley";
  const double rA = x.U(5, 9), rB = rA + x.U(2, 3.5), rC = rA;
  const double S = x.U(40, 90);
  const int n_fixed = 8;  // housing, shaft, collar, 2 bearings, 2 caps, pulley
  int budget = max_parts - n_fixed;
  const bool spacer = budget >= 1 && x.Chance(0.7);
  budget -= spacer;
  const bool end_retainer = budget >= 2 && x.Chance(0.7);
  budget -= 2 * end_retainer;
  // Screws per cap: 0, 2, 3 or 4, as many as the part budget allows (two caps).
  int cap_screws = static_cast<int>(x.Pick({0, 2, 3, 4}));
  while (cap_screws > 0 && 2 * cap_screws > budget)
    cap_screws = cap_screws == 2 ? 0 : cap_screws - 1;
  x.SetFit(m, 1.6 * S + 60);
  const double c = x.c, g = x.g;

  const double e = std::max(3.0, 0.6 * rB);  // bearing ring thickness
  const double wb = std::max(6.0, rB);
  const double rL_out = rA + c + e, rR_out = rB + c + e;
  const double seatL = rL_out + c, seatR = rR_out + c;
  const double t_u = wb + 2 * g + x.U(4, 8);
  const double ds = x.Pick({3, 4, 5}), screw_head_d = 1.6 * ds, screw_head_h = 0.7 * ds;
  const double r_bc = std::max(seatL, seatR) + 0.5 * screw_head_d + c + 1.5;
  const double R_cap = r_bc + 0.5 * screw_head_d + 2, t_c = x.U(3, 6);
  const double T_b = x.U(8, 14);

  // Along x: the uprights' inner faces at ±S/2, outer faces at ±(S/2 + t_u).
  const double xo = 0.5 * S + t_u;
  const double x_cap_out = xo + g + t_c;  // right cap's outer face
  // The spacer leaves room for the right stop lip under it (after the cap screws' heads).
  const double heads = cap_screws > 0 ? screw_head_h + g : 0, w_lip = 4;
  const double x_sp0 = x_cap_out + g, l_sp = spacer ? heads + w_lip + 2 * g + x.U(1, 6) : 0;
  const double x_p0 = spacer ? x_sp0 + l_sp + g : x_cap_out + g;  // pulley's inner face
  const int grooves = x.I(1, 3);
  const double w_p = gear ? x.U(8, 14) : grooves * x.U(8, 11) + 4;
  const double x_p1 = x_p0 + w_p;
  double R_p = gear ? 0 : x.U(2.2, 3.5) * rB;
  double gear_m = 0, gear_z = 0;
  if (gear) {
    gear_m = x.Pick({1.5, 2, 2.5});
    gear_z = x.I(
        std::max(14, static_cast<int>(std::ceil(2 * (rC + c + 4 + 1.25 * gear_m) / gear_m))), 40);
    R_p = 0.5 * gear_m * gear_z + gear_m;
  }
  const double z_a = std::max(T_b + R_cap + 3, R_p + 6);
  const double de = std::min(x.Pick({4, 5, 6}), rC);  // end screw
  m.Param("span", S);
  m.Param("shaft_radius_left", rA);
  m.Param("shaft_radius_middle", rB);
  m.Param("axis_height", z_a);
  m.Param("cap_screws_per_cap", cap_screws);
  m.Param("spacer", spacer);
  m.Param("end_retainer", end_retainer);
  m.Param(gear ? "gear_teeth" : "pulley_grooves", gear ? gear_z : grooves);
  m.Param("wheel_radius", R_p);

  // Housing: base and uprights as one U profile in the xz plane, extruded along y.
  const double W_h = 2 * (R_cap + 5), H_u = z_a + R_cap + 5;
  // Stop lips on the base just outside each cap (beyond the screw heads), up to above the cap's
  // lowest edge: with a cap on, the housing cannot slide along the shaft axis out from under the
  // bearing (the planner has no gravity; a base that slides away lets what it held float free).
  // The right lip fits only under a spacer, between the cap and the wheel.
  const double z_lip = z_a - 0.8 * R_cap;
  const double x_b0 = -xo - g - t_c - heads - g - w_lip;
  const bool right_lip = spacer;
  const double x_b1 = right_lip ? x_p0 - g : xo + 2;  // else the wheel overhangs the base
  {
    // A profile in (x, -z) extruded along y: placed with local z along +y and local x along +x,
    // local y is -z.
    std::vector<Vec2> u_profile = {{x_b0, 0}, {x_b1, 0}};
    if (right_lip) {
      u_profile.insert(u_profile.end(),
                       {{x_b1, -z_lip}, {x_b1 - w_lip, -z_lip}, {x_b1 - w_lip, -T_b}});
    } else {
      u_profile.push_back({x_b1, -T_b});
    }
    u_profile.insert(u_profile.end(), {{xo, -T_b},
                                       {xo, -H_u},
                                       {0.5 * S, -H_u},
                                       {0.5 * S, -T_b},
                                       {-0.5 * S, -T_b},
                                       {-0.5 * S, -H_u},
                                       {-xo, -H_u},
                                       {-xo, -T_b},
                                       {x_b0 + w_lip, -T_b},
                                       {x_b0 + w_lip, -z_lip},
                                       {x_b0, -z_lip}});
    Profile p;
    p.outer = u_profile;
    const Solid housing_raw =
        cad::Placed(cad::PrismZ(p, -0.5 * W_h, W_h), Vec3::Zero(), Vec3::UnitY(), Vec3::UnitX());
    std::vector<Solid> cuts = {
        cad::Cylinder({-xo - 1, 0, z_a}, Vec3::UnitX(), seatL, 1 + wb + 2 * g),
        cad::Cylinder({-xo - 1, 0, z_a}, Vec3::UnitX(), rA + c, t_u + 2),
        cad::Cylinder({xo + 1, 0, z_a}, -Vec3::UnitX(), seatR, 1 + wb + 2 * g),
        cad::Cylinder({xo + 1, 0, z_a}, -Vec3::UnitX(), rB + c, t_u + 2)};
    for (int side = 0; side < 2; ++side) {
      for (int k = 0; k < cap_screws; ++k) {
        const double a = kPi / 4 + 2 * kPi * k / cap_screws;
        const Vec3 p0(side == 0 ? -xo - 1 : xo + 1, r_bc * std::cos(a), z_a + r_bc * std::sin(a));
        cuts.push_back(cad::Cylinder(p0, side == 0 ? Vec3(Vec3::UnitX()) : Vec3(-Vec3::UnitX()),
                                     0.5 * ds + c, 1 + 1.6 * ds));
      }
    }
    m.Add("housing", "housing", cad::Cut(housing_raw, cuts));
  }
  // Bearings in their seats (outer face g inside the upright's outer face).
  m.Add("bearing1", "bearing", Ring(rA + c, rL_out, wb, {-xo + g, 0, z_a}, Vec3::UnitX()));
  m.Add("bearing2", "bearing", Ring(rB + c, rR_out, wb, {xo - g, 0, z_a}, -Vec3::UnitX()));
  // Caps: the left one closed (it covers the shaft end), the right one with the shaft's hole.
  for (int side = 0; side < 2; ++side) {
    Profile p;
    p.outer = cad::RegularPolygon(48, R_cap);
    if (side == 1) p.circle_holes.push_back({Vec2::Zero(), rB + c});
    for (int k = 0; k < cap_screws; ++k) {
      const double a = kPi / 4 + 2 * kPi * k / cap_screws;
      // Local (u, v) of a cap placed along ±x: u -> world ±y or z; use the placement's frame.
      // Local u runs along world +y on the right cap and -y on the left one (below).
      p.circle_holes.push_back(
          {Vec2((side == 0 ? -1 : 1) * r_bc * std::cos(a), r_bc * std::sin(a)), 0.5 * ds + c});
    }
    // Local z runs outward along x; local x along ±y so that local y is world +z on both sides.
    const Vec3 axis = side == 0 ? Vec3(-Vec3::UnitX()) : Vec3(Vec3::UnitX());
    const Vec3 x_dir = side == 0 ? Vec3(-Vec3::UnitY()) : Vec3(Vec3::UnitY());
    const double x0 = side == 0 ? -xo - g : xo + g;
    const std::string cap = Id("cap", side);
    m.Add(cap, "cap", cad::Placed(cad::PrismZ(p, 0, t_c), {x0, 0, z_a}, axis, x_dir));
    if (side == 0 || right_lip) {
      m.Before(side == 0 ? "bearing1" : "bearing2", cap, "the cap retains the bearing in its seat");
    }
    for (int k = 0; k < cap_screws; ++k) {
      const double a = kPi / 4 + 2 * kPi * k / cap_screws;
      const Vec3 tip(side == 0 ? -xo + 1.4 * ds : xo - 1.4 * ds, r_bc * std::cos(a),
                     z_a + r_bc * std::sin(a));
      const double shank = 1.4 * ds + g + t_c + g;
      const std::string screw = fmt::format("cap{}_screw{}", side + 1, k + 1);
      m.Add(screw, "screw", Bolt(ds, shank, screw_head_d, screw_head_h, tip, axis));
      m.Before(cap, screw, "the screw holds the cap");
    }
  }
  // Shaft: rA in the left bearing, shoulder rB from the left upright's inner face through the
  // right bearing and cap, rC on the overhang, an axial hole for the end screw.
  const double x_left = -xo + 2 * g, x_AB = -0.5 * S + g, x_BC = x_cap_out + 0.5 * g;
  const double x_end = x_p1 - g;
  const double r_eb = 0.5 * de + c, eb_depth = 1.6 * de;
  {
    std::vector<Vec2> profile = {{0, x_left}, {rA, x_left}, {rA, x_AB}, {rB, x_AB},
                                 {rB, x_BC},  {rC, x_BC},   {rC, x_end}};
    if (end_retainer) {
      profile.insert(profile.end(),
                     {{r_eb, x_end}, {r_eb, x_end - eb_depth}, {0, x_end - eb_depth}});
    } else {
      profile.push_back({0, x_end});
    }
    m.Add("shaft", "shaft", cad::Placed(cad::Revolve(profile), {0, 0, z_a}, Vec3::UnitX()));
  }
  const std::string first_on_shaft = spacer ? "spacer" : "pulley";
  if (spacer) {
    m.Add("spacer", "spacer", Ring(rC + c, rB + x.U(2, 4), l_sp, {x_sp0, 0, z_a}, Vec3::UnitX()));
    m.Before("spacer", "pulley", "the pulley holds the spacer on the shaft");
  }
  m.Before("shaft", first_on_shaft, "the shaft's shoulder cannot pass it");
  // A set collar between the uprights: with it and the shaft in, the housing cannot slide off.
  {
    const double l_col = x.U(4, 8);
    m.Add("collar", "collar",
          Ring(rB + c, rB + x.U(3, 5), l_col, {0.5 * S - g - l_col, 0, z_a}, Vec3::UnitX()));
    m.Before("collar", "shaft", "the collar sits between the uprights around the shaft");
  }
  m.Before("cap2", first_on_shaft, "it covers the cap's hole");
  if (gear) {
    m.Add("pulley", "gear",
          cad::Placed(Gear(gear_m, static_cast<int>(gear_z), 0, rC + c, w_p), {x_p0, 0, z_a},
                      Vec3::UnitX(), Vec3::UnitY()));
  } else {
    std::vector<Vec2> profile = {{rC + c, 0}, {R_p, 0}};
    const double pitch = (w_p - 4) / grooves, gw = 0.8 * pitch, gd = 0.6 * gw;
    for (int k = 0; k < grooves; ++k) {
      const double u = 2 + (k + 0.5) * pitch;
      profile.insert(profile.end(), {{R_p, u - 0.5 * gw}, {R_p - gd, u}, {R_p, u + 0.5 * gw}});
    }
    profile.insert(profile.end(), {{R_p, w_p}, {rC + c, w_p}});
    m.Add("pulley", "pulley", cad::Placed(cad::Revolve(profile), {x_p0, 0, z_a}, Vec3::UnitX()));
  }
  if (end_retainer) {
    const double tw = x.U(3, 4), x_w = x_p1 + g;
    m.Add("end_washer", "washer", Ring(r_eb, rC + c + x.U(3, 5), tw, {x_w, 0, z_a}, Vec3::UnitX()));
    const double x_tip = x_end - 1.4 * de;
    m.Add("end_screw", "screw",
          Bolt(de, x_w + tw + g - x_tip, 1.6 * de, 0.7 * de, {x_tip, 0, z_a}, Vec3::UnitX()));
    m.Before("pulley", "end_washer", "the end washer retains the pulley");
    m.Before("end_washer", "end_screw", "the screw holds the end washer");
  }
  return m;
}

// --- bracket: L brackets screwed to a base, a cover screwed to the brackets --------------------
Module Bracket(Ctx& x, int max_parts) {
  Module m;
  const int n_br = max_parts >= 5 ? x.I(1, 2) : 1;
  const int n_fs = max_parts >= 1 + n_br * 3 ? x.I(1, 2) : 1;
  int budget = max_parts - 1 - n_br * (1 + n_fs);
  const bool cover = budget >= 2 && x.Chance(0.85);
  const int n_cs = cover ? std::min(x.I(1, 2) * n_br, budget - 1) : 0;  // cover screws in all
  m.variant = n_br == 2 ? "two-brackets-top-cover" : "bracket-side-cover";
  const double d = x.Pick({4, 5, 6}), head_d = 1.6 * d, head_h = 0.8 * d;
  const double b = x.U(30, 70), t = x.U(5, 8), h = x.U(30, 70);
  const double t_w = std::max(x.U(8, 12), 1.6 * d + 4);
  const double a = std::max(x.U(15, 30), head_d + 6);
  const double span = n_br == 2 ? x.U(30, 90) : 0;  // between the webs' inner faces
  const double T_b = x.U(10, 16);
  const double W = b + 16;
  x.SetFit(m, std::hypot(n_br == 2 ? span + 2 * (t_w + a) + 16 : t_w + a + 30, W, T_b + h + 10));
  const double c = x.c, g = x.g;
  m.Param("brackets", n_br);
  m.Param("foot_screws_per_bracket", n_fs);
  m.Param("cover_screws", n_cs);
  m.Param("bracket_width", b);
  m.Param("web_height", h);
  m.Param("web_thickness", t_w);
  m.Param("screw_diameter", d);

  // Each bracket stands in a shallow locating pocket of the base, so that neither can slide
  // while the other is there.
  const double seat = x.U(1.5, 3), floor_z = T_b - seat;
  const double z0 = floor_z + g;  // brackets stand here
  const double t_c = x.U(4, 8);
  double x_lo = 0, x_hi = n_br == 1 ? t_c + 2 : 0;  // the base's extent along x, grown below
  std::vector<Solid> base_cuts;
  std::vector<double> webs;  // web x (inner face side is +x for the first)
  for (int k = 0; k < n_br; ++k) {
    // The web's inner face x_in faces the middle (or, alone, the side cover at +x); the web
    // grows outward to x_out and the foot further out to x_foot.
    const double sgn = k == 0 ? -1 : 1;
    const double x_in = n_br == 2 ? sgn * 0.5 * span : -0.5 * t_w;  // web's inner face
    const double x_out = x_in + sgn * t_w;
    const double x_foot = x_out + sgn * a;
    webs.push_back(0.5 * (x_in + x_out));
    // L profile in (x, -z), extruded along y (see Shaft's housing).
    x_lo = std::min(x_lo, x_foot);
    x_hi = std::max(x_hi, x_foot);
    std::vector<Vec2> prof;
    if (sgn < 0) {
      prof = {{x_foot, -z0},      {x_in, -z0},        {x_in, -(z0 + h)},
              {x_out, -(z0 + h)}, {x_out, -(z0 + t)}, {x_foot, -(z0 + t)}};
    } else {
      prof = {{x_in, -z0},        {x_foot, -z0},      {x_foot, -(z0 + t)},
              {x_out, -(z0 + t)}, {x_out, -(z0 + h)}, {x_in, -(z0 + h)}};
    }
    Profile p;
    p.outer = prof;
    Solid bracket =
        cad::Placed(cad::PrismZ(p, -0.5 * b, b), Vec3::Zero(), Vec3::UnitY(), Vec3::UnitX());
    std::vector<Solid> cuts;
    const std::string id = Id("bracket", k);
    const double x_fs = x_out + sgn * 0.5 * a;
    for (int s = 0; s < n_fs; ++s) {
      const double y = n_fs == 1 ? 0 : (s == 0 ? -0.25 : 0.25) * b;
      cuts.push_back(cad::Cylinder({x_fs, y, z0 - 1}, Vec3::UnitZ(), 0.5 * d + c, t + 2));
      base_cuts.push_back(
          cad::Cylinder({x_fs, y, floor_z - 1.5 * d}, Vec3::UnitZ(), 0.5 * d + c, 1.5 * d + 1));
      const std::string screw = fmt::format("bracket{}_screw{}", k + 1, s + 1);
      const double tip = floor_z - 1.3 * d;
      m.Add(screw, "screw",
            Bolt(d, z0 + t + g - tip, head_d, head_h, {x_fs, y, tip}, Vec3::UnitZ()));
      m.Before(id, screw, "the screw holds the bracket's foot down");
    }
    // Cover screw holes in the web.
    const int per_web = n_cs / n_br + (k < n_cs % n_br ? 1 : 0);
    for (int s = 0; s < per_web; ++s) {
      const double y = per_web == 1 ? 0 : (s == 0 ? -0.25 : 0.25) * b;
      if (n_br == 2) {
        cuts.push_back(cad::Cylinder({webs.back(), y, z0 + h - 1.6 * d}, Vec3::UnitZ(), 0.5 * d + c,
                                     1.6 * d + 1));
      } else {
        const double zc = z0 + t + 0.5 * (h - t);
        cuts.push_back(cad::Cylinder({x_in + 1, y, zc}, -Vec3::UnitX(), 0.5 * d + c, 1.6 * d + 1));
      }
    }
    m.Add(id, "bracket", cad::Cut(bracket, cuts));
    base_cuts.push_back(cad::Box({std::min(x_foot, x_in) - c, -0.5 * b - c, floor_z},
                                 {std::max(x_foot, x_in) + c, 0.5 * b + c, T_b + 1}));
  }
  m.Add("base", "base",
        cad::Cut(cad::Box({x_lo - 8, -0.5 * W, 0}, {x_hi + 8, 0.5 * W, T_b}), base_cuts));
  m.Param("base_length", x_hi - x_lo + 16);
  if (cover) {
    if (n_br == 2) {
      // A top cover on the two webs, screwed down into them.
      const double ov = x.U(0, 3), zc = z0 + h + g;
      Profile p;
      p.outer = Rect(webs[0] - 0.5 * t_w - ov, -0.5 * b, webs[1] + 0.5 * t_w + ov, 0.5 * b);
      std::vector<Vec3> screws;
      for (int k = 0; k < n_br; ++k) {
        const int per_web = n_cs / n_br + (k < n_cs % n_br ? 1 : 0);
        for (int s = 0; s < per_web; ++s) {
          const double y = per_web == 1 ? 0 : (s == 0 ? -0.25 : 0.25) * b;
          p.circle_holes.push_back({Vec2(webs[k], y), 0.5 * d + c});
          screws.emplace_back(webs[k], y, z0 + h - 1.4 * d);
        }
      }
      m.Add("cover", "cover", cad::PrismZ(p, zc, t_c));
      for (std::size_t s = 0; s < screws.size(); ++s) {
        const std::string id = fmt::format("cover_screw{}", s + 1);
        m.Add(id, "screw",
              Bolt(d, zc + t_c + g - screws[s].z(), head_d, head_h, screws[s], Vec3::UnitZ()));
        m.Before("cover", id, "the screw holds the cover");
      }
    } else {
      // A side cover against the lone web's inner face (x = -t_w/2, facing +x), screwed into
      // the web along -x.
      const double xf = -0.5 * t_w;
      const double zc0 = z0 + t + g, zc1 = z0 + h;
      Profile p;
      // Profile in (y, z) -> local (u, v); placed with local z along +x.
      p.outer = Rect(-0.5 * b, zc0, 0.5 * b, zc1);
      std::vector<Vec3> tips;
      for (int s = 0; s < n_cs; ++s) {
        const double y = n_cs == 1 ? 0 : (s == 0 ? -0.25 : 0.25) * b;
        const double zc = z0 + t + 0.5 * (h - t);
        p.circle_holes.push_back({Vec2(y, zc), 0.5 * d + c});
        tips.emplace_back(xf - 1.4 * d, y, zc);
      }
      m.Add("cover", "cover",
            cad::Placed(cad::PrismZ(p, xf + g, t_c), Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()));
      for (std::size_t s = 0; s < tips.size(); ++s) {
        const std::string id = fmt::format("cover_screw{}", s + 1);
        m.Add(id, "screw",
              Bolt(d, xf + g + t_c + g - tips[s].x(), head_d, head_h, tips[s], Vec3::UnitX()));
        m.Before("cover", id, "the screw holds the cover");
      }
    }
  }
  return m;
}

// --- box: a box with divider panels in grooves, items, a lid and latch pins ---------------------
Module Box(Ctx& x, int max_parts) {
  Module m;
  const bool lid = max_parts >= 3 && x.Chance(0.9);
  int budget = max_parts - 1 - (lid ? 1 : 0);
  const int n_latch = lid ? std::min(x.I(1, 2), budget) : 0;
  budget -= n_latch;
  const int n_panels = x.I(0, std::clamp(budget, 0, 3));
  budget -= n_panels;
  m.variant = lid ? "lid-and-latches" : "open";
  const double L = x.U(60, 140), W = x.U(50, 100), H = x.U(30, 70);
  const double t = x.U(3.5, 6), t_f = x.U(3, 6);
  x.SetFit(m, std::hypot(L, W, H));
  const double c = x.c, g = x.g;
  const double r_l = x.U(2.5, 4), h_l = x.U(8, 14), lug = 2 * r_l + 2 * c + 8;
  const double t_p = x.U(3, 5), e = 0.5 * t;
  m.Param("length", L);
  m.Param("width", W);
  m.Param("height", H);
  m.Param("wall", t);
  m.Param("panels", n_panels);
  m.Param("latches", n_latch);

  // Outline with latch ribs on the ±x walls (the lugs run the full height).
  auto outline = [&](double grow) {
    std::vector<Vec2> o;
    const double hx = 0.5 * L, hy = 0.5 * W, hl = 0.5 * lug;
    o.push_back({-hx, -hy});
    o.push_back({hx, -hy});
    if (n_latch >= 1) {
      o.insert(o.end(), {{hx, -hl}, {hx + lug + grow, -hl}, {hx + lug + grow, hl}, {hx, hl}});
    }
    o.push_back({hx, hy});
    o.push_back({-hx, hy});
    if (n_latch >= 2) {
      o.insert(o.end(), {{-hx, hl}, {-hx - lug - grow, hl}, {-hx - lug - grow, -hl}, {-hx, -hl}});
    }
    return o;
  };
  std::vector<Vec2> latch_xy;
  for (int k = 0; k < n_latch; ++k)
    latch_xy.emplace_back((k == 0 ? 1 : -1) * (0.5 * L + 0.5 * lug), 0);

  // Panels at evenly spaced x; grooves in the ±y walls.
  std::vector<double> panel_x;
  for (int k = 0; k < n_panels; ++k) panel_x.push_back(-0.5 * L + L * (k + 1) / (n_panels + 1));
  std::vector<Solid> cuts = {
      cad::Box({-0.5 * L + t, -0.5 * W + t, t_f}, {0.5 * L - t, 0.5 * W - t, H + 1})};
  for (double px : panel_x) {
    for (int s : {-1, 1}) {
      const double y_in = s * (0.5 * W - t);
      cuts.push_back(cad::Box({px - 0.5 * t_p - c, std::min(y_in - s * 0.5, y_in + s * e), t_f},
                              {px + 0.5 * t_p + c, std::max(y_in - s * 0.5, y_in + s * e), H + 1}));
    }
  }
  for (const Vec2& l : latch_xy) {
    cuts.push_back(cad::Cylinder({l.x(), l.y(), H - h_l}, Vec3::UnitZ(), r_l + c, h_l + 1));
  }
  Profile body;
  body.outer = outline(0);
  m.Add("box", "box", cad::Cut(cad::PrismZ(body, 0, H), cuts));
  for (std::size_t k = 0; k < panel_x.size(); ++k) {
    const double hy = 0.5 * W - t + e - c;
    m.Add(Id("panel", static_cast<int>(k)), "panel",
          cad::Box({panel_x[k] - 0.5 * t_p, -hy, t_f + g}, {panel_x[k] + 0.5 * t_p, hy, H - g}));
    if (lid) m.Before(Id("panel", static_cast<int>(k)), "lid", "the lid closes the panel's groove");
  }
  // Items in the compartments.
  std::vector<double> walls = {-0.5 * L + t};
  for (double px : panel_x) walls.push_back(px);
  walls.push_back(0.5 * L - t);
  int items = 0;
  for (std::size_t k = 0; k + 1 < walls.size() && budget > 0; ++k) {
    const double x0 = walls[k] + (k == 0 ? 0 : 0.5 * t_p) + 2,
                 x1 = walls[k + 1] - (k + 2 == walls.size() ? 0 : 0.5 * t_p) - 2;
    // An open box with nothing in it yet gets an item: a blueprint has at least two parts.
    const bool needed = !lid && panel_x.empty() && items == 0;
    if (x1 - x0 < 12 || (!needed && !x.Chance(0.6))) continue;
    const double hy = 0.5 * W - t - 2;
    const double h_item = x.U(0.3, 0.8) * (H - t_f);
    const std::string id = Id("item", items++);
    if (x.Chance(0.5)) {
      const double sx = x.U(0.4, 0.9) * (x1 - x0), sy = x.U(0.4, 0.9) * 2 * hy;
      m.Add(id, "block",
            cad::Box({0.5 * (x0 + x1) - 0.5 * sx, -0.5 * sy, t_f + g},
                     {0.5 * (x0 + x1) + 0.5 * sx, 0.5 * sy, t_f + g + h_item}));
    } else {
      const double r = x.U(0.3, 0.45) * std::min(x1 - x0, 2 * hy);
      m.Add(id, "cylinder", Pin(r, h_item, {0.5 * (x0 + x1), 0, t_f + g}, Vec3::UnitZ()));
    }
    if (lid) m.Before(id, "lid", "the lid closes the compartment");
    --budget;
  }
  m.Param("items", items);
  if (lid) {
    const double t_l = x.U(3, 6), z_l = H + g;
    Profile p;
    p.outer = outline(0);
    for (const Vec2& l : latch_xy) p.circle_holes.push_back({l, r_l + c});
    m.Add("lid", "lid", cad::PrismZ(p, z_l, t_l));
    for (int k = 0; k < n_latch; ++k) {
      const Vec2& l = latch_xy[k];
      // A drop latch: pin through the lid's lug into the box's, a knob on top.
      const double z0 = H - h_l + g, z_knob = z_l + t_l + g, knob_r = 1.8 * r_l, knob_h = x.U(4, 7);
      const std::vector<Vec2> profile = {{0, 0},
                                         {r_l, 0},
                                         {r_l, z_knob - z0},
                                         {knob_r, z_knob - z0},
                                         {knob_r, z_knob - z0 + knob_h},
                                         {0, z_knob - z0 + knob_h}};
      const std::string id = Id("latch", k);
      m.Add(id, "latch", cad::Placed(cad::Revolve(profile), {l.x(), l.y(), z0}, Vec3::UnitZ()));
      m.Before("lid", id, "the latch pins the lid to the box");
    }
  }
  return m;
}

// --- slide: sliders in a T-channel locked by a key, or bars in L-shaped slots --------------------
Module Slide(Ctx& x, int max_parts, bool mix_module) {
  Module m;
  const bool channel = x.Chance(0.5) || mix_module;
  if (channel) {
    m.variant = "t-channel-key";
    const int n_s = x.I(1, std::clamp(max_parts - 2, 1, 3));
    double Lr = x.U(80, 160);
    const double Wr = x.U(40, 70);
    const double w_n = x.U(0.25, 0.4) * Wr, lip = x.U(4, 7);
    const double w_c = std::min(w_n + 2 * x.U(4, 8), Wr - 12), h_c = x.U(6, 10);
    const double Hr = std::max(x.U(20, 35), lip + h_c + 5);
    const double end_wall = x.U(6, 10), k_w = x.U(6, 10);
    std::vector<double> lengths(n_s);
    for (double& l : lengths) l = x.U(15, 30);
    double used = end_wall;
    for (double l : lengths) used += l;
    Lr = std::max(Lr, used + k_w + 20);
    x.SetFit(m, std::hypot(Lr, Wr, Hr + 20));
    const double c = x.c, g = x.g;
    const double z_cf = Hr - lip - h_c;
    m.Param("rail_length", Lr);
    m.Param("rail_width", Wr);
    m.Param("rail_height", Hr);
    m.Param("sliders", n_s);
    const double x_closed = -0.5 * Lr + end_wall;
    double xs = x_closed + g;
    std::vector<double> starts;
    for (double l : lengths) {
      starts.push_back(xs);
      xs += l + g;
    }
    const double x_k = xs;  // keyway starts right after the last slider
    std::vector<Solid> cuts = {
        cad::Box({x_closed, -0.5 * w_c, z_cf}, {0.5 * Lr + 1, 0.5 * w_c, Hr - lip}),
        cad::Box({x_closed, -0.5 * w_n, Hr - lip - 0.5}, {0.5 * Lr + 1, 0.5 * w_n, Hr + 1}),
        cad::Box({x_k, -0.5 * w_c - c, z_cf}, {x_k + k_w, 0.5 * w_c + c, Hr + 1})};
    m.Add("rail", "rail",
          cad::Cut(cad::Box({-0.5 * Lr, -0.5 * Wr, 0}, {0.5 * Lr, 0.5 * Wr, Hr}), cuts));
    const double W_car = x.U(0.6, 1.0) * Wr, t_car = x.U(6, 12);
    for (int k = 0; k < n_s; ++k) {
      // T profile in (y, z), extruded along x.
      const double fy = 0.5 * w_c - c, ny = 0.5 * w_n - c, cy = 0.5 * W_car;
      const double z1 = z_cf + g, z2 = Hr - lip - g, z3 = Hr + g, z4 = Hr + g + t_car;
      Profile p;
      p.outer = {{-fy, z1}, {fy, z1},  {fy, z2},  {ny, z2},  {ny, z3},  {cy, z3},
                 {cy, z4},  {-cy, z4}, {-cy, z3}, {-ny, z3}, {-ny, z2}, {-fy, z2}};
      m.Add(Id("slider", k), "slider",
            cad::Placed(cad::PrismZ(p, starts[k], lengths[k]), Vec3::Zero(), Vec3::UnitX(),
                        Vec3::UnitY()));
      if (k > 0)
        m.Before(Id("slider", k - 1), Id("slider", k), "the outer slider blocks the channel");
    }
    m.Add("key", "key",
          cad::Box({x_k + c, -0.5 * w_c, z_cf + g}, {x_k + k_w - c, 0.5 * w_c, Hr + x.U(5, 10)}));
    m.Before(Id("slider", n_s - 1), "key", "the key closes the channel");
    return m;
  }
  m.variant = "l-slot";
  m.straight_removals = false;
  const int n_bars = max_parts >= 5 ? x.I(1, 2) : 1;
  const double s = x.U(6, 10), run = x.U(10, 20);
  const double Wi = x.U(30, 60), t_w = x.U(5, 8), t_f = x.U(5, 8);
  const double z_b = t_f + x.U(8, 14), Hf = z_b + s + x.U(10, 20);
  const double l_b = x.U(0.5, 0.9) * (s + run) + s, k_l = x.U(6, 10);
  const double cell = k_l + l_b + run + s + 12;
  const double Lf = n_bars * cell + 10;
  x.SetFit(m, std::hypot(Lf, Wi + 2 * t_w, Hf));
  const double c = x.c, g = x.g;
  m.Param("frame_length", Lf);
  m.Param("frame_inner_width", Wi);
  m.Param("slot_width", s);
  m.Param("slot_run", run);
  m.Param("bars", n_bars);
  // U profile in (y, z), extruded along x.
  const double hy = 0.5 * Wi, oy = hy + t_w;
  Profile p;
  p.outer = {{-oy, 0}, {oy, 0}, {oy, Hf}, {hy, Hf}, {hy, t_f}, {-hy, t_f}, {-hy, Hf}, {-oy, Hf}};
  const Solid frame =
      cad::Placed(cad::PrismZ(p, -0.5 * Lf, Lf), Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY());
  std::vector<Solid> cuts;
  for (int k = 0; k < n_bars; ++k) {
    const double x0 = -0.5 * Lf + 5 + k * cell + k_l + g + l_b - s;  // vertical leg's -x side
    cuts.push_back(cad::Box({x0, -oy - 1, z_b}, {x0 + s, oy + 1, Hf + 1}));
    cuts.push_back(cad::Box({x0, -oy - 1, z_b}, {x0 + s + run, oy + 1, z_b + s}));
    // The bar: a block between the walls, its pin (along y) at the end of the horizontal leg.
    const double pin_x = x0 + run + 0.5 * s, pin_z = z_b + 0.5 * s;
    const double h_b = std::min(x.U(10, 16), 2 * (pin_z - t_f - g));
    const Solid block = cad::Box({pin_x - l_b + 0.5 * s, -hy + c, pin_z - 0.5 * h_b},
                                 {pin_x + 0.5 * s, hy - c, pin_z + 0.5 * h_b});
    // A square tenon, not a round pin: a round one is a hinge, and the bar swings past the key.
    const Solid pin = cad::Box({pin_x - 0.5 * s + c, -oy + g, pin_z - 0.5 * s + c},
                               {pin_x + 0.5 * s - c, oy - g, pin_z + 0.5 * s - c});
    const std::string bar = Id("bar", k), key = Id("key", k);
    m.Add(bar, "bar", cad::Fuse(block, {pin}));
    // The key stands behind the bar (towards -x) so that it cannot slide back to the leg.
    const double bx0 = pin_x - l_b + 0.5 * s;
    m.Add(key, "key",
          cad::Box({bx0 - g - k_l, -hy + c, t_f + g},
                   {bx0 - g, hy - c, pin_z + 0.5 * h_b + x.U(2, 6)}));
    m.Before(bar, key, "the key stops the bar from sliding back to the slot's open leg");
  }
  m.Add("frame", "frame", cad::Cut(frame, cuts));
  return m;
}

// --- gears: a train of spur gears on shafts, under a top plate on posts --------------------------
Module Gears(Ctx& x, int max_parts) {
  Module m;
  const int n_g = x.I(2, std::clamp((max_parts - 1) / 2, 2, 4));
  const bool top = max_parts >= 1 + 2 * n_g + 5 && x.Chance(0.6);
  m.variant = top ? "train-with-top-plate" : "open-train";
  const double mod = x.Pick({1.5, 2, 2.5, 3});
  std::vector<int> teeth(n_g);
  for (int& z : teeth) z = x.I(12, 36);
  const double width = x.U(6, 14), backlash = x.U(0.15, 0.3) * mod;
  std::vector<double> ra(n_g), rf(n_g);
  for (int k = 0; k < n_g; ++k) {
    ra[k] = 0.5 * mod * teeth[k] + mod;
    rf[k] = 0.5 * mod * teeth[k] - 1.25 * mod;
  }
  // Chain layout, bent by random angles; non-neighbours must stay clear of each other.
  std::vector<Vec2> centres;
  std::vector<double> dirs;
  for (int attempt = 0;; ++attempt) {
    if (attempt > 50) throw std::runtime_error("gears: no layout");
    centres = {Vec2::Zero()};
    dirs.clear();
    double angle = x.U(-0.3, 0.3);
    for (int k = 0; k + 1 < n_g; ++k) {
      const double a = 0.5 * mod * (teeth[k] + teeth[k + 1]) + backlash;
      dirs.push_back(angle);
      centres.push_back(centres.back() + a * Vec2(std::cos(angle), std::sin(angle)));
      angle += x.U(-0.9, 0.9);
    }
    bool ok = true;
    for (int i = 0; i < n_g; ++i) {
      for (int j = i + 2; j < n_g; ++j)
        ok = ok && (centres[i] - centres[j]).norm() > ra[i] + ra[j] + 3;
    }
    if (ok) break;
  }
  Eigen::AlignedBox2d extent;
  for (int k = 0; k < n_g; ++k) {
    extent.extend(centres[k] - Vec2::Constant(ra[k]));
    extent.extend(centres[k] + Vec2::Constant(ra[k]));
  }
  const Vec2 mid = extent.center();
  for (Vec2& p : centres) p -= mid;
  extent.translate(-mid);
  x.SetFit(m, std::hypot(extent.sizes().x() + 30, extent.sizes().y() + 30, 50));
  const double c = x.c, g = x.g;
  double r_s = x.U(3, 5);
  for (double r : rf) r_s = std::min(r_s, r - c - 3);
  const double T_b = x.U(10, 16), hole = x.U(6, 10), collar = x.U(2, 5), r_col = r_s + x.U(1.5, 3);
  const double z_g0 = T_b + g + collar + g, z_g1 = z_g0 + width;
  m.Param("module", mod);
  m.Param("gears", n_g);
  m.Param("gear_width", width);
  m.Param("shaft_radius", r_s);
  m.Param("top_plate", top);

  // Phases so that each gear's tooth meets its neighbour's gap on the line of centres.
  std::vector<double> phase(n_g, x.U(0, 2 * kPi));
  for (int k = 0; k + 1 < n_g; ++k) {
    const double pa = 2 * kPi / teeth[k], pb = 2 * kPi / teeth[k + 1];
    const double q = (phase[k] - dirs[k]) / pa;
    const double f = q - std::round(q);
    phase[k + 1] = dirs[k] + kPi - f * pb + 0.5 * pb;
  }
  // Top plate, posts and screws.
  const double t_tp = x.U(4, 8), z_tp = z_g1 + g;
  const double r_post = x.U(4.5, 6), ds = r_post >= 5.5 ? 5 : 4;
  Eigen::AlignedBox2d plate = extent;
  std::vector<Vec2> posts;
  if (top) {
    double margin = 4;
    for (int attempt = 0;; ++attempt) {
      plate = Eigen::AlignedBox2d(extent.min() - Vec2::Constant(margin),
                                  extent.max() + Vec2::Constant(margin));
      posts = {plate.min() + Vec2::Constant(r_post + 3), plate.max() - Vec2::Constant(r_post + 3)};
      bool ok = true;
      for (const Vec2& p : posts) {
        for (int k = 0; k < n_g; ++k) ok = ok && (p - centres[k]).norm() > ra[k] + r_post + 3;
      }
      if (ok || attempt > 30) break;
      margin += 3;
    }
  }
  Eigen::AlignedBox2d base = top ? plate : extent;
  base.extend(base.min() - Vec2::Constant(8));
  base.extend(base.max() + Vec2::Constant(8));
  std::vector<Solid> base_cuts;
  for (int k = 0; k < n_g; ++k) {
    const Vec2& p = centres[k];
    base_cuts.push_back(
        cad::Cylinder({p.x(), p.y(), T_b - hole}, Vec3::UnitZ(), r_s + c, hole + 1));
    const double z_top = top ? z_tp + 0.6 * t_tp : z_g1 + x.U(2, 6);
    const double zt = T_b - hole + g, ch = 0.3;
    const std::vector<Vec2> profile = {{0, 0},
                                       {r_s - ch, 0},
                                       {r_s, ch},
                                       {r_s, T_b + g - zt},
                                       {r_col, T_b + g - zt},
                                       {r_col, z_g0 - g - zt},
                                       {r_s, z_g0 - g - zt},
                                       {r_s, z_top - zt},
                                       {0, z_top - zt}};
    const std::string shaft = Id("shaft", k), gear = Id("gear", k);
    m.Add(shaft, "shaft", cad::Placed(cad::Revolve(profile), {p.x(), p.y(), zt}, Vec3::UnitZ()));
    m.Add(gear, "gear",
          cad::Translated(Gear(mod, teeth[k], phase[k], r_s + c, width), {p.x(), p.y(), z_g0}));
    m.Before(shaft, gear, "the shaft's collar cannot pass the gear's bore");
    if (top) m.Before(gear, "top_plate", "the top plate holds the gear on its shaft");
    m.Param(fmt::format("teeth{}", k + 1), teeth[k]);
  }
  if (top) {
    const double ph = x.U(6, 10);
    Profile p;
    p.outer = Rect(plate.min().x(), plate.min().y(), plate.max().x(), plate.max().y());
    for (const Vec2& q : centres) p.circle_holes.push_back({q, r_s + c});
    for (const Vec2& q : posts) p.circle_holes.push_back({q, 0.5 * ds + c});
    m.Add("top_plate", "plate", cad::PrismZ(p, z_tp, t_tp));
    for (std::size_t k = 0; k < posts.size(); ++k) {
      const Vec2& q = posts[k];
      base_cuts.push_back(
          cad::Cylinder({q.x(), q.y(), T_b - ph}, Vec3::UnitZ(), r_post + c, ph + 1));
      const double z0 = T_b - ph + g, z1 = z_tp - g, sh = 1.6 * ds;
      const std::vector<Vec2> profile = {{0, 0},
                                         {r_post, 0},
                                         {r_post, z1 - z0},
                                         {0.5 * ds + c, z1 - z0},
                                         {0.5 * ds + c, z1 - z0 - sh},
                                         {0, z1 - z0 - sh}};
      const std::string post = Id("post", static_cast<int>(k)),
                        screw = Id("screw", static_cast<int>(k));
      m.Add(post, "post", cad::Placed(cad::Revolve(profile), {q.x(), q.y(), z0}, Vec3::UnitZ()));
      const double tip = z1 - 1.4 * ds;
      m.Add(
          screw, "screw",
          Bolt(ds, z_tp + t_tp + g - tip, 1.6 * ds, 0.7 * ds, {q.x(), q.y(), tip}, Vec3::UnitZ()));
      m.Before(post, "top_plate", "the top plate covers the post");
      m.Before("top_plate", screw, "the screw holds the top plate");
    }
  }
  m.Add(
      "base", "base",
      cad::Cut(cad::Box({base.min().x(), base.min().y(), 0}, {base.max().x(), base.max().y(), T_b}),
               base_cuts));
  return m;
}

Eigen::AlignedBox3d Bounds(const std::vector<CadPart>& parts) {
  Bnd_Box box;
  for (const CadPart& p : parts) BRepBndLib::AddOptimal(p.solid, box, false, false);
  double x0, y0, z0, x1, y1, z1;
  box.Get(x0, y0, z0, x1, y1, z1);
  return Eigen::AlignedBox3d(Vec3(x0, y0, z0), Vec3(x1, y1, z1));
}

// The part a module stands on: the lowest one.
const CadPart& BasePart(const Module& m) {
  const CadPart* lowest = &m.parts.front();
  double z_min = Bounds({m.parts.front()}).min().z();
  for (const CadPart& p : m.parts) {
    const double z = Bounds({p}).min().z();
    if (z < z_min - 1e-9) {
      z_min = z;
      lowest = &p;
    }
  }
  return *lowest;
}

}  // namespace

Module BuildFamily(Family family, Rng& rng, int max_parts, bool mix_module) {
  Ctx x{rng};
  switch (family) {
    case Family::kPlates:
      return Plates(x, max_parts);
    case Family::kShaft:
      return Shaft(x, max_parts);
    case Family::kBracket:
      return Bracket(x, max_parts);
    case Family::kBox:
      return Box(x, max_parts);
    case Family::kSlide:
      return Slide(x, max_parts, mix_module);
    case Family::kGears:
      return Gears(x, max_parts);
    case Family::kMix:
      return BuildMix(rng, max_parts);
  }
  throw std::logic_error("unknown family");
}

Module BuildMix(Rng& rng, int max_parts) {
  // Two different families side by side along x, each module's base part (the one resting on
  // z = 0) seated in its own pocket of a pallet, so that the pallet and the bases lock each other
  // as one base would.
  Ctx x{rng};
  const std::vector<Family>& all = AllFamilies();
  // No L-slot module in a mix: the planner's pushes did not solve one there (mix-s1-000001,
  // bracket + L-slot: no sequence), though the same bar alone comes out by a push.
  // Each module gets at most 9 parts. Under a smaller part budget the modules' budgets shrink
  // with it, and since a family may go over a small budget, a pair that still does not fit
  // (with the pallet) is drawn again, up to 50 times; the smallest mixes have about 7 parts.
  const int module_max = std::clamp((max_parts - 1) / 2, 3, 9);
  const bool capped = max_parts < kMaxBlueprintParts;  // the full budget draws once, as always
  Family a = Family::kPlates, b = Family::kPlates;
  Module ma, mb;
  for (int attempt = 0; attempt < 50; ++attempt) {
    a = all[rng.UniformIndex(6)];
    b = all[rng.UniformIndex(5)];
    if (b == a) b = all[5];
    ma = BuildFamily(a, rng, x.I(3, module_max), true);
    mb = BuildFamily(b, rng, x.I(3, module_max), true);
    if (!capped || 1 + ma.parts.size() + mb.parts.size() <= static_cast<std::size_t>(max_parts)) {
      break;
    }
  }
  const double spacing = x.U(8, 20), t = x.U(10, 14), depth = x.U(2, 2.8), rim = x.U(8, 14);
  auto param = [](const Module& mod, const char* name) {
    for (const auto& [k, v] : mod.parameters) {
      if (k == name) return v;
    }
    return 0.0;
  };
  const double pc = std::max(param(ma, "clearance"), param(mb, "clearance")), pg = 0.5 * pc;
  const Eigen::AlignedBox3d ba = Bounds(ma.parts), bb = Bounds(mb.parts);
  const double z_seat = t - depth + pg;
  const double total = ba.sizes().x() + spacing + bb.sizes().x();
  const Vec3 off_a(-0.5 * total - ba.min().x(), -ba.center().y(), z_seat);
  const Vec3 off_b(-0.5 * total + ba.sizes().x() + spacing - bb.min().x(), -bb.center().y(),
                   z_seat);
  const double half_y = 0.5 * std::max(ba.sizes().y(), bb.sizes().y()) + rim;
  std::vector<Solid> pockets;
  for (const auto& [mod, off] : {std::pair{&ma, off_a}, std::pair{&mb, off_b}}) {
    const Eigen::AlignedBox3d base = Bounds({BasePart(*mod)});
    const Vec3 lo = base.min() + off, hi = base.max() + off;
    pockets.push_back(
        cad::Box({lo.x() - pc, lo.y() - pc, t - depth}, {hi.x() + pc, hi.y() + pc, t + 1}));
  }
  Module m;
  m.variant = fmt::format("{}+{}", ToString(a), ToString(b));
  m.straight_removals = ma.straight_removals && mb.straight_removals;
  m.Param("pallet_thickness", t);
  m.Param("pocket_depth", depth);
  m.Param("clearance", pc);
  m.Param("gap", pg);
  m.Add("pallet", "pallet",
        cad::Cut(cad::Box({-0.5 * total - rim, -half_y, 0}, {0.5 * total + rim, half_y, t}),
                 pockets));
  for (const auto& [mod, off, prefix] :
       {std::tuple{&ma, off_a, "a_"}, std::tuple{&mb, off_b, "b_"}}) {
    for (const CadPart& p : mod->parts) m.Add(prefix + p.id, p.kind, cad::Translated(p.solid, off));
    for (const Precedence& q : mod->precedence)
      m.Before(prefix + q.before, prefix + q.after, q.reason);
    for (const auto& [k, v] : mod->parameters) m.Param(prefix + k, v);
    m.Before("pallet", prefix + BasePart(*mod).id, "the module's base sits in the pallet's pocket");
  }
  return m;
}

}  // namespace assemble::generate::internal

//! WGS84 geodetic coordinates, Earth-centred Earth-fixed (ECEF) coordinates and a local NED
//! frame about a reference point (MODEL.md 11), in `f64`, exactly (no flat-earth
//! approximation).
//!
//! * [`Geodetic`]: latitude and longitude in degrees (north and east positive), altitude in
//!   metres above the WGS84 ellipsoid (not above mean sea level: a GNSS receiver's "ellipsoid
//!   height"; the geoid separation, tens of metres, is the caller's business).
//! * [`Geodetic::to_ecef`] is the closed form `X = (N + h) cos(phi) cos(lambda)`,
//!   `Y = (N + h) cos(phi) sin(lambda)`, `Z = (N (1 - e^2) + h) sin(phi)`,
//!   `N = a / sqrt(1 - e^2 sin^2(phi))`.
//! * [`Geodetic::from_ecef`] inverts it with Bowring's iteration on the parametric latitude
//!   (Bowring 1976, "Transformation from spatial to geographical coordinates", Survey Review
//!   23(181)): it converges cubically; three iterations reach a fixed point of `f64` for any
//!   point from 100 km below the ellipsoid to far above it, and it runs until the latitude stops
//!   changing (at most [`MAX_ITERATIONS`]). The height is
//!   `h = p cos(phi) + Z sin(phi) - a sqrt(1 - e^2 sin^2(phi))`, which is well conditioned at
//!   every latitude, the poles included (the textbook `p / cos(phi) - N` is not).
//! * [`LocalFrame`]: the tangent plane at a reference point. NED (x north, y east, z down; PX4
//!   and MAVLink's local frame) is the rotation of the ECEF offset from the reference,
//!   `ned = R^T (ecef - ecef_ref)` with the columns of `R` the north, east and down unit vectors
//!   at the reference; it is exact (a rotation of an exact difference), so far from the
//!   reference the "down" of a point is its drop below the reference's tangent plane (the
//!   Earth's curvature: about 0.8 m at 3.2 km), not its height difference.
//!   [`LocalFrame::model`] gives the model frame of MODEL.md 1-4 (x east, y north, z up).
//!
//! Errors: a non-finite input is [`Error::NonFinite`]; a latitude beyond +-90 degrees, a
//! longitude beyond +-180 degrees, an altitude more than [`MIN_ALTITUDE`] below the ellipsoid
//! (the inverse is only defined and tested down to there) or above [`MAX_ALTITUDE`] are
//! [`Error::OutOfRange`]. Longitudes of exactly -180 and 180 are both accepted (the same
//! meridian). The maths is `libm::` by path, with no fused multiply-add: the same bits on every
//! machine.

use crate::error::Error;

/// WGS84 semi-major axis `a`, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening `f = 1 / 298.257223563`.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS84 semi-minor axis `b = a (1 - f)`, m.
pub const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);
/// First eccentricity squared `e^2 = f (2 - f)`.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Second eccentricity squared `e'^2 = e^2 / (1 - e^2)`.
pub const WGS84_EP2: f64 = WGS84_E2 / (1.0 - WGS84_E2);

/// The lowest altitude accepted, m (100 km below the ellipsoid: deeper than any mine, and the
/// inverse's convergence is established down to there).
pub const MIN_ALTITUDE: f64 = -100_000.0;
/// The highest altitude accepted, m (ten Earth radii: far beyond any aircraft; a bound keeps
/// every product finite).
pub const MAX_ALTITUDE: f64 = 10.0 * WGS84_A;
/// The most Bowring iterations [`Geodetic::from_ecef`] runs (it stops earlier when the latitude
/// stops changing; three suffice in the accepted range).
pub const MAX_ITERATIONS: u32 = 8;

const DEG: f64 = core::f64::consts::PI / 180.0;

/// A WGS84 position: latitude and longitude in degrees, altitude in metres above the ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Geodetic {
    /// Latitude, degrees north, `[-90, 90]`.
    pub lat: f64,
    /// Longitude, degrees east, `[-180, 180]`.
    pub lon: f64,
    /// Altitude above the WGS84 ellipsoid, m.
    pub alt: f64,
}

impl Geodetic {
    /// A checked position (see the module docs for the accepted ranges).
    pub fn new(lat: f64, lon: f64, alt: f64) -> Result<Self, Error> {
        let g = Geodetic { lat, lon, alt };
        g.validate()?;
        Ok(g)
    }

    /// Checks the ranges of the module docs.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.lat.is_finite() {
            return Err(Error::NonFinite("lat"));
        }
        if !self.lon.is_finite() {
            return Err(Error::NonFinite("lon"));
        }
        if !self.alt.is_finite() {
            return Err(Error::NonFinite("alt"));
        }
        if !(-90.0..=90.0).contains(&self.lat) {
            return Err(Error::OutOfRange("lat (beyond +-90 degrees)"));
        }
        if !(-180.0..=180.0).contains(&self.lon) {
            return Err(Error::OutOfRange("lon (beyond +-180 degrees)"));
        }
        if !(MIN_ALTITUDE..=MAX_ALTITUDE).contains(&self.alt) {
            return Err(Error::OutOfRange("alt (beyond -100 km to 10 Earth radii)"));
        }
        Ok(())
    }

    /// ECEF coordinates `[X, Y, Z]`, m (closed form; the position is checked first).
    pub fn to_ecef(&self) -> Result<[f64; 3], Error> {
        self.validate()?;
        let (sp, cp) = sin_cos(self.lat * DEG);
        let (sl, cl) = sin_cos(self.lon * DEG);
        let n = prime_vertical(sp);
        let r = (n + self.alt) * cp;
        Ok([r * cl, r * sl, (n * (1.0 - WGS84_E2) + self.alt) * sp])
    }

    /// The position of ECEF coordinates `[X, Y, Z]` (m), by Bowring's iteration (module docs).
    /// On the polar axis the longitude is 0. Errors: non-finite coordinates, or a point whose
    /// altitude is outside the accepted range (the Earth's centre included).
    pub fn from_ecef(ecef: [f64; 3]) -> Result<Self, Error> {
        let [x, y, z] = ecef;
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(Error::NonFinite("ecef"));
        }
        let p = libm::hypot(x, y);
        // Reject far-out points before any product can overflow.
        if p > WGS84_A + MAX_ALTITUDE + 1.0 || libm::fabs(z) > WGS84_A + MAX_ALTITUDE + 1.0 {
            return Err(Error::OutOfRange("alt (beyond -100 km to 10 Earth radii)"));
        }
        let lon = if p == 0.0 {
            0.0
        } else {
            libm::atan2(y, x) / DEG
        };
        // Parametric latitude beta, first guess from the point's direction.
        let (mut sb, mut cb) = unit(z * WGS84_A, p * WGS84_B);
        let mut phi = f64::NAN;
        for _ in 0..MAX_ITERATIONS {
            let next = libm::atan2(
                z + WGS84_EP2 * WGS84_B * sb * sb * sb,
                p - WGS84_E2 * WGS84_A * cb * cb * cb,
            );
            if next == phi {
                break;
            }
            phi = next;
            let (sp, cp) = sin_cos(phi);
            (sb, cb) = unit((1.0 - WGS84_F) * sp, cp);
        }
        let (sp, cp) = sin_cos(phi);
        let alt = p * cp + z * sp - WGS84_A * libm::sqrt(1.0 - WGS84_E2 * sp * sp);
        // Also catches the centre (and points near it), where the latitude is undefined. A
        // point converted from an altitude at a limit comes back within rounding (1 mm of
        // slack) of it: clamped, so that its conversions accept it.
        if !(MIN_ALTITUDE - 1e-3..=MAX_ALTITUDE + 1e-3).contains(&alt) {
            return Err(Error::OutOfRange("alt (beyond -100 km to 10 Earth radii)"));
        }
        let g = Geodetic {
            lat: phi / DEG,
            lon,
            alt: alt.clamp(MIN_ALTITUDE, MAX_ALTITUDE),
        };
        g.validate()?;
        Ok(g)
    }
}

/// `N(phi) = a / sqrt(1 - e^2 sin^2 phi)`, from `sin(phi)`.
fn prime_vertical(sin_phi: f64) -> f64 {
    WGS84_A / libm::sqrt(1.0 - WGS84_E2 * sin_phi * sin_phi)
}

fn sin_cos(a: f64) -> (f64, f64) {
    (libm::sin(a), libm::cos(a))
}

/// `(s, c) / |(s, c)|` (`(0, 1)` for the zero vector).
fn unit(s: f64, c: f64) -> (f64, f64) {
    let r = libm::hypot(s, c);
    if r == 0.0 { (0.0, 1.0) } else { (s / r, c / r) }
}

/// The local tangent frame at a reference point: NED (and the model frame) about it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LocalFrame {
    origin: Geodetic,
    ecef: [f64; 3],
    /// Rows: the north, east and down unit vectors at the origin, in ECEF.
    rot: [[f64; 3]; 3],
}

impl LocalFrame {
    /// The frame about `origin` (checked).
    pub fn new(origin: Geodetic) -> Result<Self, Error> {
        let ecef = origin.to_ecef()?;
        let (sp, cp) = sin_cos(origin.lat * DEG);
        let (sl, cl) = sin_cos(origin.lon * DEG);
        let rot = [
            [-sp * cl, -sp * sl, cp],  // north
            [-sl, cl, 0.0],            // east
            [-cp * cl, -cp * sl, -sp], // down
        ];
        Ok(LocalFrame { origin, ecef, rot })
    }

    /// The reference point.
    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// The reference point's ECEF coordinates, m.
    pub fn origin_ecef(&self) -> [f64; 3] {
        self.ecef
    }

    /// NED coordinates (m) of ECEF coordinates (m). Errors: non-finite coordinates.
    pub fn ned_from_ecef(&self, ecef: [f64; 3]) -> Result<[f64; 3], Error> {
        if !ecef.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite("ecef"));
        }
        let d = [
            ecef[0] - self.ecef[0],
            ecef[1] - self.ecef[1],
            ecef[2] - self.ecef[2],
        ];
        Ok(self.rot.map(|r| r[0] * d[0] + r[1] * d[1] + r[2] * d[2]))
    }

    /// ECEF coordinates (m) of NED coordinates (m). Errors: non-finite coordinates.
    pub fn ecef_from_ned(&self, ned: [f64; 3]) -> Result<[f64; 3], Error> {
        if !ned.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite("ned"));
        }
        let r = &self.rot;
        let mut out = self.ecef;
        for (i, o) in out.iter_mut().enumerate() {
            *o += r[0][i] * ned[0] + r[1][i] * ned[1] + r[2][i] * ned[2];
        }
        Ok(out)
    }

    /// NED coordinates (m) of a geodetic position (checked).
    pub fn ned(&self, g: &Geodetic) -> Result<[f64; 3], Error> {
        self.ned_from_ecef(g.to_ecef()?)
    }

    /// The geodetic position of NED coordinates (m).
    pub fn geodetic(&self, ned: [f64; 3]) -> Result<Geodetic, Error> {
        Geodetic::from_ecef(self.ecef_from_ned(ned)?)
    }

    /// Model-frame coordinates (MODEL.md 1-4: x east, y north, z up), m, of a geodetic
    /// position: NED `(n, e, d)` becomes `(e, n, -d)`.
    pub fn model(&self, g: &Geodetic) -> Result<[f64; 3], Error> {
        let [n, e, d] = self.ned(g)?;
        Ok([e, n, -d])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dms(d: f64, m: f64, s: f64) -> f64 {
        d + m / 60.0 + s / 3600.0
    }

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    /// IOGP Publication 373-7-2 (Geomatics Guidance Note 7, part 2), the worked example of
    /// EPSG method 9602 (geographic/geocentric conversions, section 4.1.1 in its 2019 revision):
    /// 53 deg 48' 33.82" N, 2 deg 07' 46.38" E, h = 73.0 m on WGS84 is
    /// X = 3771793.968, Y = 140253.342, Z = 5124304.349 m (given to the millimetre).
    #[test]
    fn iogp_geocentric_example() {
        let g = Geodetic::new(dms(53.0, 48.0, 33.82), dms(2.0, 7.0, 46.38), 73.0).unwrap();
        let x = g.to_ecef().unwrap();
        let want = [3_771_793.968, 140_253.342, 5_124_304.349];
        assert!(close(x, want, 0.0005 + 1e-9), "{x:?}");
        // And back, from the published ECEF (its rounding is 0.5 mm: 1e-8 degrees is 1.1 mm).
        let b = Geodetic::from_ecef(want).unwrap();
        assert!(
            (b.lat - g.lat).abs() < 1e-8 && (b.lon - g.lon).abs() < 1e-8,
            "{b:?}"
        );
        assert!((b.alt - 73.0).abs() < 0.001, "{b:?}");
    }

    /// The same publication's topocentric examples (EPSG methods 9836 and 9837, sections
    /// 4.1.2-4.1.3): origin 55 N, 5 E, 200 m (ECEF 3652755.3058, 319574.6799, 5201547.3536);
    /// the point above is at U (east) = -189013.869, V (north) = -128642.040,
    /// W (up) = -4220.171 m.
    #[test]
    fn iogp_topocentric_example() {
        let o = Geodetic::new(55.0, 5.0, 200.0).unwrap();
        let f = LocalFrame::new(o).unwrap();
        let oe = f.origin_ecef();
        assert!(
            close(
                oe,
                [3652755.3058, 319574.6799, 5201547.3536],
                0.00005 + 1e-9
            ),
            "{oe:?}"
        );
        let p = Geodetic::new(dms(53.0, 48.0, 33.82), dms(2.0, 7.0, 46.38), 73.0).unwrap();
        let ned = f.ned(&p).unwrap();
        let want_ned = [-128_642.040, -189_013.869, 4_220.171];
        assert!(close(ned, want_ned, 0.0005 + 1e-9), "{ned:?}");
        // Geocentric/topocentric (9836) from the published ECEF of the point.
        let ned2 = f
            .ned_from_ecef([3_771_793.968, 140_253.342, 5_124_304.349])
            .unwrap();
        assert!(close(ned2, want_ned, 0.001), "{ned2:?}");
        assert_eq!(f.model(&p).unwrap(), [ned[1], ned[0], -ned[2]]);
        // And back, to the millimetre.
        let back = f.geodetic(want_ned).unwrap();
        let again = f.ned(&back).unwrap();
        assert!(close(again, want_ned, 1e-6), "{again:?}");
    }

    /// Round trips over a grid of latitudes (the poles included), longitudes (both sides of the
    /// antimeridian) and altitudes: geodetic -> ECEF -> geodetic to well below a millimetre
    /// (the position error is measured in metres, along each axis).
    #[test]
    fn round_trips_everywhere() {
        let lats = [
            -90.0,
            -89.999_999,
            -60.0,
            -33.3,
            0.0,
            1e-9,
            45.0,
            71.2,
            89.9999,
            90.0,
        ];
        let lons = [
            -180.0,
            -179.999_99,
            -90.0,
            -1.5,
            0.0,
            37.0,
            120.0,
            179.999_99,
            180.0,
        ];
        let alts = [
            -100_000.0,
            -50.0,
            0.0,
            73.0,
            3000.0,
            400_000.0,
            36_000_000.0,
        ];
        let mut worst: f64 = 0.0;
        for &lat in &lats {
            for &lon in &lons {
                for &alt in &alts {
                    let g = Geodetic::new(lat, lon, alt).unwrap();
                    let e = g.to_ecef().unwrap();
                    let b = Geodetic::from_ecef(e).unwrap();
                    let e2 = b.to_ecef().unwrap();
                    for i in 0..3 {
                        worst = worst.max((e[i] - e2[i]).abs());
                    }
                    assert!((b.alt - alt).abs() < 1e-6, "{g:?} -> {b:?}");
                    assert!((b.lat - lat).abs() < 1e-11, "{g:?} -> {b:?}");
                    if lat.abs() < 90.0 {
                        // Off the axis the longitude is recovered; +-180 stay on their side.
                        let dl = (b.lon - lon).abs();
                        assert!(dl < 1e-9 || (dl - 360.0).abs() < 1e-9, "{g:?} -> {b:?}");
                    }
                }
            }
        }
        assert!(worst < 1e-6, "worst ECEF round-trip error {worst} m");
    }

    #[test]
    fn poles_and_the_axis() {
        let n = Geodetic::new(90.0, 0.0, 0.0).unwrap().to_ecef().unwrap();
        assert!(n[0].abs() < 1e-9 && n[1].abs() < 1e-9);
        assert!((n[2] - WGS84_B).abs() < 1e-6, "{n:?}");
        let s = Geodetic::from_ecef([0.0, 0.0, -WGS84_B - 10.0]).unwrap();
        assert_eq!((s.lat, s.lon), (-90.0, 0.0));
        assert!((s.alt - 10.0).abs() < 1e-6, "{s:?}");
        // The equator: a + h on the x axis.
        let q = Geodetic::from_ecef([WGS84_A + 5.0, 0.0, 0.0]).unwrap();
        assert_eq!((q.lat, q.lon), (0.0, 0.0));
        assert!((q.alt - 5.0).abs() < 1e-9);
        // NED at the north pole: north points along -X at longitude 0, down along -Z.
        let f = LocalFrame::new(Geodetic::new(90.0, 0.0, 0.0).unwrap()).unwrap();
        let p = f.ned_from_ecef([-100.0, 0.0, WGS84_B]).unwrap();
        assert!(close(p, [100.0, 0.0, 0.0], 1e-9), "{p:?}");
    }

    /// A field across the antimeridian: the local frame is continuous there (one metre of
    /// longitude east of 180 W is east of 180 E).
    #[test]
    fn across_the_antimeridian() {
        let lat = -16.8;
        let f = LocalFrame::new(Geodetic::new(lat, 179.9995, 20.0).unwrap()).unwrap();
        let east = f
            .ned(&Geodetic::new(lat, -179.9995, 20.0).unwrap())
            .unwrap();
        let west = f.ned(&Geodetic::new(lat, 179.9985, 20.0).unwrap()).unwrap();
        // 0.001 degrees of longitude at this latitude: (N + h) cos(lat) * 0.001 deg.
        let sp = libm::sin(lat * DEG);
        let arc = (prime_vertical(sp) + 20.0) * libm::cos(lat * DEG) * 0.001 * DEG;
        assert!((east[1] - arc).abs() < 1e-3 && (west[1] + arc).abs() < 1e-3);
        assert!(east[0].abs() < 0.01 && (east[0] - west[0]).abs() < 1e-6);
        let back = f.geodetic(east).unwrap();
        assert!((back.lon + 179.9995).abs() < 1e-10, "{back:?}");
        // Antimeridian of exactly +-180: the same point.
        let a = Geodetic::new(10.0, 180.0, 0.0).unwrap().to_ecef().unwrap();
        let b = Geodetic::new(10.0, -180.0, 0.0).unwrap().to_ecef().unwrap();
        assert!(close(a, b, 1e-8));
    }

    /// NED is a rotation: distances are kept, and NED -> ECEF -> NED is exact to rounding.
    #[test]
    fn ned_is_a_rotation() {
        let f = LocalFrame::new(Geodetic::new(-37.81, 144.96, 31.0).unwrap()).unwrap();
        for ned in [
            [0.0, 0.0, 0.0],
            [120.0, -40.0, -30.0],
            [-2500.0, 3100.0, 1.5],
        ] {
            let e = f.ecef_from_ned(ned).unwrap();
            let o = f.origin_ecef();
            let d =
                libm::sqrt((e[0] - o[0]).powi(2) + (e[1] - o[1]).powi(2) + (e[2] - o[2]).powi(2));
            let n = libm::sqrt(ned[0] * ned[0] + ned[1] * ned[1] + ned[2] * ned[2]);
            assert!((d - n).abs() < 1e-8);
            assert!(close(f.ned_from_ecef(e).unwrap(), ned, 1e-8));
        }
        // A point 10 m above the origin is 10 m "up" (its NED down is -10).
        let up = f
            .ned(&Geodetic::new(-37.81, 144.96, 41.0).unwrap())
            .unwrap();
        assert!(close(up, [0.0, 0.0, -10.0], 1e-8), "{up:?}");
        // Curvature: 3.2 km east on the ellipsoid drops below the tangent plane by ~0.8 m.
        let lon = 144.96 + 3200.0 / (6.37e6 * libm::cos(-37.81 * DEG)) / DEG;
        let far = f.ned(&Geodetic::new(-37.81, lon, 31.0).unwrap()).unwrap();
        assert!(far[2] > 0.7 && far[2] < 0.9, "{far:?}");
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert_eq!(
            Geodetic::new(f64::NAN, 0.0, 0.0),
            Err(Error::NonFinite("lat"))
        );
        assert_eq!(
            Geodetic::new(0.0, f64::INFINITY, 0.0),
            Err(Error::NonFinite("lon"))
        );
        assert_eq!(
            Geodetic::new(0.0, 0.0, f64::NAN),
            Err(Error::NonFinite("alt"))
        );
        assert!(matches!(
            Geodetic::new(90.000_001, 0.0, 0.0),
            Err(Error::OutOfRange(_))
        ));
        assert!(matches!(
            Geodetic::new(-91.0, 0.0, 0.0),
            Err(Error::OutOfRange(_))
        ));
        assert!(matches!(
            Geodetic::new(0.0, 180.5, 0.0),
            Err(Error::OutOfRange(_))
        ));
        assert!(matches!(
            Geodetic::new(0.0, 0.0, -2e5),
            Err(Error::OutOfRange(_))
        ));
        // A hand-built out-of-range value is refused where it is used.
        let bad = Geodetic {
            lat: 95.0,
            lon: 0.0,
            alt: 0.0,
        };
        assert!(bad.to_ecef().is_err() && LocalFrame::new(bad).is_err());
        assert_eq!(
            Geodetic::from_ecef([f64::NAN, 0.0, 0.0]),
            Err(Error::NonFinite("ecef"))
        );
        assert!(matches!(
            Geodetic::from_ecef([0.0; 3]),
            Err(Error::OutOfRange(_))
        ));
        assert!(matches!(
            Geodetic::from_ecef([1e300, 0.0, 0.0]),
            Err(Error::OutOfRange(_))
        ));
        let f = LocalFrame::new(Geodetic::new(0.0, 0.0, 0.0).unwrap()).unwrap();
        assert_eq!(
            f.ecef_from_ned([0.0, f64::NAN, 0.0]),
            Err(Error::NonFinite("ned"))
        );
        assert_eq!(
            f.ned_from_ecef([f64::INFINITY, 0.0, 0.0]),
            Err(Error::NonFinite("ecef"))
        );
    }
}

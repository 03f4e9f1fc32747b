//! The parameters are serde values: they round-trip through postcard exactly.

use feedback::{Level, Params, Strategy};

#[test]
fn params_levels_and_strategies_round_trip_through_postcard() {
    for strategy in Strategy::ALL {
        for level in [Level::Lo, Level::Hi, Level::ExHi] {
            let p = Params {
                strategy,
                constant_level: level,
                open_loop_period: 35e-6,
                lim: 0.1 + f64::EPSILON,
                ..Params::default()
            };
            let bytes = postcard::to_allocvec(&p).unwrap();
            assert_eq!(postcard::from_bytes::<Params>(&bytes).unwrap(), p);
        }
    }
    for level in Level::ALL {
        let bytes = postcard::to_allocvec(&level).unwrap();
        assert_eq!(bytes, [level.index() as u8], "the variant index");
        assert_eq!(postcard::from_bytes::<Level>(&bytes).unwrap(), level);
    }
}

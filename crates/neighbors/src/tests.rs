//! The grid search against the brute-force oracle, and the robustness cases.

use super::*;
use glam::Vec3;
use proptest::prelude::*;

/// Runs the grid search on `sets` with every set searching every set and `filters` applied,
/// and compares each list with the brute-force oracle; self-searches both ways, finding each
/// pair once and completing the lists by symmetry, and finding every pair from both ends.
fn check_against_oracle(
    sets: &[Vec<Vec3>],
    radius: f32,
    filters: &[Option<PairFilter>],
) -> Result<(), TestCaseError> {
    for half_self_scan in [true, false] {
        check_against_oracle_with(sets, radius, filters, half_self_scan)?;
    }
    Ok(())
}

/// [`check_against_oracle`] with self-searches that find each pair once or not.
fn check_against_oracle_with(
    sets: &[Vec<Vec3>],
    radius: f32,
    filters: &[Option<PairFilter>],
    half_self_scan: bool,
) -> Result<(), TestCaseError> {
    let mut search = NeighborSearch::new(radius).unwrap();
    search.half_self_scan = half_self_scan;
    let ids: Vec<SetId> = sets.iter().map(|_| search.add_set()).collect();
    for &id in &ids {
        search.enable_search(id, &ids).unwrap();
    }
    for (&id, f) in ids.iter().zip(filters) {
        search.set_pair_filter(id, f.clone()).unwrap();
    }
    let slices: Vec<&[Vec3]> = sets.iter().map(|s| s.as_slice()).collect();
    search.update(&slices).unwrap();
    for (q, &qid) in ids.iter().enumerate() {
        for (t, &tid) in ids.iter().enumerate() {
            let filter = if q == t { filters[q].as_ref() } else { None };
            let expected = brute_force(&sets[q], &sets[t], radius, q == t, filter).unwrap();
            let got = search.neighbors(qid, tid).unwrap();
            prop_assert_eq!(got, &expected, "sets ({}, {})", q, t);
        }
    }
    Ok(())
}

/// A cloud mixing uniform points, coincident duplicates and points snapped to cell faces.
fn cloud(max_len: usize, extent: f32, radius: f32) -> impl Strategy<Value = Vec<Vec3>> {
    let point = prop_oneof![
        4 => (0.0..extent, 0.0..extent, 0.0..extent).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        1 => (0u32..8, 0u32..8, 0u32..8).prop_map(move |(x, y, z)| {
            // Exactly on multiples of the radius (cell faces) and at distance exactly `radius`.
            Vec3::new(x as f32 * radius, y as f32 * radius, z as f32 * radius)
        }),
    ];
    proptest::collection::vec(point, 0..max_len).prop_flat_map(|pts| {
        let n = pts.len();
        // Duplicate some points to make coincident pairs.
        proptest::collection::vec(0..n.max(1), 0..(n / 4 + 1)).prop_map(move |dups| {
            let mut pts = pts.clone();
            if !pts.is_empty() {
                for d in dups {
                    pts.push(pts[d]);
                }
            }
            pts
        })
    })
}

fn random_filter(n: usize, seed: u64) -> Option<PairFilter> {
    if n < 2 {
        return None;
    }
    // Deterministic pseudo-random pairs, biased to nearby indices like springs of a lattice.
    let mut state = seed | 1;
    let mut pairs = Vec::new();
    for _ in 0..(2 * n) {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let i = (state % n as u64) as u32;
        let j = ((u64::from(i) + 1 + (state >> 32) % 8) % n as u64) as u32;
        pairs.push((i, j));
    }
    Some(PairFilter::from_pairs(n, &pairs).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn grid_matches_brute_force_one_set(points in cloud(300, 1.0, 0.1), radius in 0.02f32..0.3) {
        check_against_oracle(&[points], radius, &[None])?;
    }

    #[test]
    fn grid_matches_brute_force_three_sets_with_filter(
        fluid in cloud(200, 1.0, 0.1),
        body in cloud(100, 1.0, 0.1),
        wall in cloud(100, 1.0, 0.1),
        seed in any::<u64>(),
    ) {
        let filter = random_filter(body.len(), seed);
        check_against_oracle(&[fluid, body, wall], 0.1, &[None, filter, None])?;
    }

    /// Lists spanning many query chunks (each chunk writes its own rows' offsets) and a
    /// transposed pair whose rows are a set of another size.
    #[test]
    fn many_chunk_lists_match_brute_force(
        fluid in cloud(1500, 1.0, 0.05),
        wall in cloud(700, 1.0, 0.05),
    ) {
        check_against_oracle(&[fluid, wall], 0.05, &[None, None])?;
    }

    /// A set whose points do not move between updates keeps its bins (walls); one whose
    /// points moved, even one point by a hair, or whose grid changed, is binned again.
    #[test]
    fn repeated_updates_with_a_static_set_match_brute_force(
        fluid in cloud(200, 1.0, 0.1),
        moved in cloud(200, 1.2, 0.1),
        wall in cloud(150, 1.0, 0.1),
        nudge in 0usize..150,
    ) {
        let radius = 0.1;
        let mut search = NeighborSearch::new(radius).unwrap();
        let (f, w) = (search.add_set(), search.add_set());
        search.enable_search(f, &[f, w]).unwrap();
        search.enable_search(w, &[f, w]).unwrap();
        let check = |search: &NeighborSearch, sets: [&[Vec3]; 2]| -> Result<(), TestCaseError> {
            for (q, qid) in [(0, f), (1, w)] {
                for (t, tid) in [(0, f), (1, w)] {
                    let expected = brute_force(sets[q], sets[t], radius, q == t, None).unwrap();
                    prop_assert_eq!(search.neighbors(qid, tid).unwrap(), &expected);
                }
            }
            Ok(())
        };
        search.update(&[&fluid, &wall]).unwrap();
        check(&search, [&fluid, &wall])?;
        // The fluid moves (the grid may grow); the walls stay.
        search.update(&[&moved, &wall]).unwrap();
        check(&search, [&moved, &wall])?;
        // One wall point moves by a few ulps.
        let mut nudged = wall.clone();
        if !nudged.is_empty() {
            let k = nudge % nudged.len();
            nudged[k].x = f32::from_bits(nudged[k].x.to_bits() + 3);
        }
        search.update(&[&moved, &nudged]).unwrap();
        check(&search, [&moved, &nudged])?;
    }

    /// With a Verlet skin, every update's lists equal those of a search without one (and the
    /// oracle's), through small moves that reuse the candidates, a jump past the skin that must
    /// rebuild them, a permutation of the particles, and a changed pair filter.
    #[test]
    fn skin_lists_equal_lists_without_a_skin(
        fluid in cloud(250, 1.0, 0.1),
        body in cloud(80, 1.0, 0.1),
        wall in cloud(120, 1.0, 0.1),
        skin_fraction in 0.02f32..0.6,
        moves in proptest::collection::vec((-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0), 1..6),
        seed in 0u64..1000,
    ) {
        let radius = 0.1;
        let skin = skin_fraction * radius;
        let make = |skin: f32| {
            let mut search = NeighborSearch::new(radius).unwrap();
            search.set_skin(skin).unwrap();
            let ids = [search.add_set(), search.add_set(), search.add_set()];
            search.enable_search(ids[0], &ids).unwrap();
            search.enable_search(ids[1], &ids[..2]).unwrap();
            search.enable_search(ids[2], &ids[..1]).unwrap();
            search.set_pair_filter(ids[1], random_filter(body.len(), seed)).unwrap();
            (search, ids)
        };
        let (mut with_skin, ids) = make(skin);
        let (mut without, _) = make(0.0);
        let mut sets = [fluid.clone(), body.clone(), wall.clone()];
        let step = |sets: &[Vec<Vec3>; 3],
                        with_skin: &mut NeighborSearch,
                        without: &mut NeighborSearch|
         -> Result<(), TestCaseError> {
            let slices = [&sets[0][..], &sets[1][..], &sets[2][..]];
            with_skin.update(&slices).unwrap();
            without.update(&slices).unwrap();
            for (q, t) in [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0)] {
                let a = with_skin.neighbors(ids[q], ids[t]).unwrap();
                let b = without.neighbors(ids[q], ids[t]).unwrap();
                prop_assert_eq!(a, b, "sets ({}, {})", q, t);
            }
            let filter = with_skin.pair_filter(ids[1]).unwrap().cloned();
            let expected = brute_force(&sets[1], &sets[1], radius, true, filter.as_ref()).unwrap();
            prop_assert_eq!(with_skin.neighbors(ids[1], ids[1]).unwrap(), &expected);
            Ok(())
        };
        step(&sets, &mut with_skin, &mut without)?;
        for (k, &(ax, ay, az)) in moves.iter().enumerate() {
            // Mostly moves within a quarter of the skin, which keep the candidates; every
            // third move reaches up to three skins; and in between, one fluid particle in
            // eleven goes up to three skins while the rest stay within a quarter (a partial
            // refresh, where so few move far).
            // Each particle moves its own pseudo-random way, so that some pairs close in
            // head-on, the case the rebuild threshold exists for.
            let (moving, _) = sets.split_at_mut(2);
            let (f, b) = moving.split_at_mut(1);
            for (i, p) in f[0].iter_mut().chain(b[0].iter_mut()).enumerate() {
                let scale = match k % 3 {
                    2 => 3.0 * skin,
                    1 if i % 11 == 0 && i < fluid.len() => 3.0 * skin,
                    _ => 0.3 * skin,
                };
                let mut state = (seed ^ ((i as u64) << 20) ^ ((k as u64) << 40))
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15);
                let mut unit = || {
                    state ^= state >> 29;
                    state = state.wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    (state >> 40) as f32 / (1u64 << 23) as f32 - 1.0
                };
                let direction = Vec3::new(unit() * ax, unit() * ay, unit() * az);
                *p += scale * direction;
            }
            step(&sets, &mut with_skin, &mut without)?;
        }
        // A permutation of the fluid (a cell-order reorder) must not go unnoticed.
        sets[0].reverse();
        step(&sets, &mut with_skin, &mut without)?;
        // Neither may a new pair filter.
        with_skin.set_pair_filter(ids[1], random_filter(sets[1].len(), seed + 1)).unwrap();
        without.set_pair_filter(ids[1], random_filter(sets[1].len(), seed + 1)).unwrap();
        step(&sets, &mut with_skin, &mut without)?;
        let counts = with_skin.counts();
        prop_assert_eq!(counts.updates, moves.len() as u64 + 3);
        prop_assert!(counts.rebuilds >= 1 && counts.rebuilds + counts.refreshes <= counts.updates);
    }

    /// Two particles that start just beyond the radius and close in head-on, in uneven steps:
    /// the rebuild must come before they are within the radius, whatever their start.
    #[test]
    fn skin_never_misses_a_pair_closing_head_on(
        gap_in_skins in 0.5f32..2.0,
        direction in (-1.0f32..1.0, -1.0f32..1.0, 0.1f32..1.0),
        steps in proptest::collection::vec((0.0f32..0.2, 0.0f32..0.2), 4..16),
    ) {
        let (radius, skin) = (0.1f32, 0.02f32);
        let axis = Vec3::new(direction.0, direction.1, direction.2).normalize();
        let mut search = NeighborSearch::new(radius).unwrap();
        search.set_skin(skin).unwrap();
        let a = search.add_set();
        search.enable_search(a, &[a]).unwrap();
        // A bystander far away keeps the grid from depending on the pair alone.
        let mut points = vec![
            Vec3::splat(0.3),
            Vec3::splat(0.3) + axis * (radius + gap_in_skins * skin),
            Vec3::splat(2.0),
        ];
        for &(first, second) in &steps {
            search.update(&[&points]).unwrap();
            let expected = brute_force(&points, &points, radius, true, None).unwrap();
            prop_assert_eq!(search.neighbors(a, a).unwrap(), &expected);
            points[0] += axis * (first * skin);
            points[1] -= axis * (second * skin);
        }
    }

    #[test]
    fn grid_matches_brute_force_sparse_huge_box(
        points in proptest::collection::vec(
            (-1e6f32..1e6, -1e6f32..1e6, -1e6f32..1e6).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
            0..200,
        ),
        clustered in cloud(100, 3.0, 1.0),
    ) {
        // Far-apart points plus a dense cluster: the bounding box holds ~10^18 cells of 1 m.
        let mut all = points;
        all.extend(clustered);
        check_against_oracle(&[all], 1.0, &[None])?;
    }

    #[test]
    fn filtered_pairs_never_appear_and_nothing_else_is_lost(
        points in cloud(200, 0.5, 0.1), seed in any::<u64>()
    ) {
        let filter = random_filter(points.len(), seed);
        let mut search = NeighborSearch::new(0.1).unwrap();
        let s = search.add_set();
        search.enable_search(s, &[s]).unwrap();
        search.set_pair_filter(s, filter.clone()).unwrap();
        search.update(&[&points]).unwrap();
        let unfiltered = brute_force(&points, &points, 0.1, true, None).unwrap();
        let list = search.neighbors(s, s).unwrap();
        for i in 0..points.len() {
            let got = list.neighbors(i);
            for &j in unfiltered.neighbors(i) {
                let excluded = filter.as_ref().is_some_and(|f| f.contains(i as u32, j));
                prop_assert_eq!(got.contains(&j), !excluded, "pair ({}, {})", i, j);
            }
            prop_assert!(got.windows(2).all(|w| w[0] < w[1]), "not ascending");
        }
    }

    #[test]
    fn one_and_two_threads_give_identical_lists(points in cloud(3000, 1.0, 0.05)) {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut search = NeighborSearch::new(0.05).unwrap();
                let s = search.add_set();
                search.enable_search(s, &[s]).unwrap();
                search.update(&[&points]).unwrap();
                search.neighbors(s, s).unwrap().clone()
            })
        };
        prop_assert_eq!(run(1), run(2));
    }

    /// Sets stored in cell order are gathered without sorting (the table knows they are in
    /// order): their lists must still be the oracle's, ascending, alone and beside a second set
    /// in cell order and a third not.
    #[test]
    fn sets_in_cell_order_match_brute_force(
        a in cloud(300, 1.0, 0.1),
        b in cloud(200, 1.0, 0.1),
        c in cloud(100, 1.0, 0.1),
        radius in 0.05f32..0.2,
    ) {
        let in_cell_order = |points: &[Vec3]| {
            let mut sorted = points.to_vec();
            cell_order_of(points, radius).unwrap().apply_all(&mut [&mut sorted]).unwrap();
            sorted
        };
        let (a, b) = (in_cell_order(&a), in_cell_order(&b));
        check_against_oracle(std::slice::from_ref(&a), radius, &[None])?;
        check_against_oracle(&[a, b, c], radius, &[None, None, None])?;
    }

    #[test]
    fn cell_order_permutation_keeps_neighbour_sets(points in cloud(300, 1.0, 0.1)) {
        let mut search = NeighborSearch::new(0.1).unwrap();
        let s = search.add_set();
        search.enable_search(s, &[s]).unwrap();
        search.update(&[&points]).unwrap();
        let before = search.neighbors(s, s).unwrap().clone();
        let perm = search.cell_order(s).unwrap();
        // With one set, the search's grid is the set's own: the history-free order agrees.
        prop_assert_eq!(&cell_order_of(&points, 0.1).unwrap(), &perm);
        let mut reordered = points.clone();
        let mut ids: Vec<u32> = (0..points.len() as u32).collect();
        perm.apply_all(&mut [&mut reordered, &mut ids]).unwrap();
        search.update(&[&reordered]).unwrap();
        let after = search.neighbors(s, s).unwrap();
        for new_i in 0..points.len() {
            let old_i = ids[new_i] as usize;
            let mut mapped: Vec<u32> = after.neighbors(new_i).iter().map(|&j| ids[j as usize]).collect();
            mapped.sort_unstable();
            prop_assert_eq!(mapped.as_slice(), before.neighbors(old_i));
        }
        // Morton order is a valid permutation too.
        let morton = Permutation::morton(&points, 0.1).unwrap();
        prop_assert_eq!(morton.len(), points.len());
    }
}

#[test]
fn empty_and_single_particle_sets() {
    let mut search = NeighborSearch::new(0.1).unwrap();
    let empty = search.add_set();
    let single = search.add_set();
    search.enable_search(empty, &[empty, single]).unwrap();
    search.enable_search(single, &[empty, single]).unwrap();
    search.update(&[&[], &[Vec3::new(0.3, 0.2, 0.1)]]).unwrap();
    assert!(search.neighbors(empty, single).unwrap().is_empty());
    assert_eq!(search.neighbors(single, empty).unwrap().len(), 1);
    assert!(search
        .neighbors(single, single)
        .unwrap()
        .neighbors(0)
        .is_empty());
    // All sets empty.
    search.update(&[&[], &[]]).unwrap();
    assert_eq!(search.neighbors(single, single).unwrap().len(), 0);
}

#[test]
fn non_finite_positions_are_a_clear_error() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut search = NeighborSearch::new(0.1).unwrap();
        let a = search.add_set();
        let b = search.add_set();
        search.enable_search(a, &[a, b]).unwrap();
        let good = vec![Vec3::ZERO; 5];
        let mut broken = vec![Vec3::ONE; 5];
        broken[3].y = bad;
        let err = search.update(&[&good, &broken]).unwrap_err();
        assert!(
            matches!(
                err,
                SearchError::NonFinitePosition {
                    set: 1,
                    index: 3,
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            search.neighbors(a, a).is_err(),
            "stale lists must not be served"
        );
    }
}

#[test]
fn bad_arguments_are_errors() {
    assert!(NeighborSearch::new(0.0).is_err());
    assert!(NeighborSearch::new(f32::NAN).is_err());
    let mut search = NeighborSearch::new(1.0).unwrap();
    let a = search.add_set();
    assert_eq!(
        search.update(&[]),
        Err(SearchError::SetCountMismatch {
            expected: 1,
            found: 0
        })
    );
    assert!(search.enable_search(a, &[SetId(7)]).is_err());
    search
        .set_pair_filter(a, Some(PairFilter::from_pairs(3, &[(0, 1)]).unwrap()))
        .unwrap();
    assert!(matches!(
        search.update(&[&[Vec3::ZERO; 2]]),
        Err(SearchError::SizeMismatch { .. })
    ));
    assert!(PairFilter::from_pairs(2, &[(0, 2)]).is_err());
    assert!(PairFilter::from_csr(&[0, 2], &[1]).is_err());
    assert!(Permutation::from_new_to_old(vec![0, 0]).is_err());
    let p = Permutation::from_new_to_old(vec![1, 0]).unwrap();
    let mut short = vec![1.0f32];
    let mut ok = vec![1.0f32, 2.0];
    assert!(p.apply_all(&mut [&mut ok, &mut short]).is_err());
    assert_eq!(ok, vec![1.0, 2.0], "nothing changed on error");
}

/// A search of one set with the given radius and skin, and a cubic lattice of `side³` points
/// 5 cm apart for it.
fn skin_lattice(side: usize, radius: f32, skin: f32) -> (NeighborSearch, SetId, Vec<Vec3>) {
    let mut search = NeighborSearch::new(radius).unwrap();
    search.set_skin(skin).unwrap();
    let a = search.add_set();
    search.enable_search(a, &[a]).unwrap();
    let points = (0..side * side * side)
        .map(|i| {
            let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
            Vec3::new(x as f32, y as f32, z as f32) * 0.05
        })
        .collect();
    (search, a, points)
}

/// Adds to `search` a static wall set, a `side × side` square of spacing 0.05 m at a height
/// of `y_spacings` spacings, which searches set `a` and is searched by it (`a` also searching
/// itself).
fn add_wall_square(
    search: &mut NeighborSearch,
    a: SetId,
    side: usize,
    y_spacings: f32,
) -> (SetId, Vec<Vec3>) {
    let w = search.add_set();
    search.enable_search(a, &[a, w]).unwrap();
    search.enable_search(w, &[a]).unwrap();
    let wall = (0..side * side)
        .map(|k| Vec3::new((k % side) as f32, y_spacings, (k / side) as f32) * 0.05)
        .collect();
    (w, wall)
}

/// Moves whose two largest add up to less than the skin reuse the candidate lists; once they
/// reach it, the grid is scanned again.
#[test]
fn small_moves_reuse_the_skin_candidates_and_large_ones_rebuild() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(10, radius, 0.02);
    let check = |search: &NeighborSearch, points: &[Vec3], rebuilds: u64| {
        let expected = brute_force(points, points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &expected);
        assert_eq!(search.counts().rebuilds, rebuilds);
    };
    search.update(&[&points]).unwrap();
    check(&search, &points, 1);
    // Everything moves 8 mm: 16 mm for the two largest, under the 20 mm skin.
    for _ in 0..4 {
        for p in &mut points {
            p.x += 0.002;
        }
        search.update(&[&points]).unwrap();
        check(&search, &points, 1);
    }
    // One particle 8.7 mm from its reference: 16.7 mm, still under.
    points[17].y += 0.0035;
    search.update(&[&points]).unwrap();
    check(&search, &points, 1);
    assert_eq!(search.counts().refreshes, 0);
    // 12.4 mm: 20.4 mm, over; but only that one particle moved half the skin (10 mm) or
    // more, so it alone is searched afresh: a refresh, not a rebuild.
    points[17].y += 0.006;
    search.update(&[&points]).unwrap();
    check(&search, &points, 1);
    assert_eq!(search.counts().refreshes, 1);
    // Everything 8 mm more, across: 11.3 mm each, all of them past half the skin, a rebuild.
    for p in &mut points {
        p.z += 0.008;
    }
    search.update(&[&points]).unwrap();
    check(&search, &points, 2);
    assert_eq!(search.counts().refreshes, 1);
    assert_eq!(search.counts().updates, 8);
}

/// `next_update_scans` says what the update does, filter, refresh or scan, and the update
/// does it; after a `true` the set may be permuted into cell order and the lists still equal
/// the oracle's; `start_afresh` makes the next update scan.
#[test]
fn the_search_says_before_an_update_whether_it_scans() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(10, radius, 0.02);
    let step = |search: &mut NeighborSearch, points: &mut Vec<Vec3>, scans: bool| {
        let rebuilds = search.counts().rebuilds;
        assert_eq!(search.next_update_scans(&[points]).unwrap(), scans);
        if scans {
            let order = cell_order_of(points, search.scan_radius()).unwrap();
            order.apply_all(&mut [points]).unwrap();
        }
        search.update(&[points]).unwrap();
        assert_eq!(search.counts().rebuilds, rebuilds + u64::from(scans));
        let expected = brute_force(points, points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &expected);
    };
    // Reversed, so the first scan's reorder moves every particle.
    points.reverse();
    step(&mut search, &mut points, true);
    // 4 mm for everyone, 8 mm for the two largest, under the 20 mm skin: a filter.
    for p in points.iter_mut() {
        p.x += 0.004;
    }
    step(&mut search, &mut points, false);
    // One particle 18.4 mm from its reference: over the skin with the next largest, but the
    // only one past half of it: a refresh, not a scan.
    points[17].y += 0.018;
    step(&mut search, &mut points, false);
    assert_eq!(search.counts().refreshes, 1);
    // Everyone past half the skin: a scan.
    for p in points.iter_mut() {
        p.z += 0.011;
    }
    step(&mut search, &mut points, true);
    // Asked afresh, the next update scans even without a move.
    search.start_afresh();
    step(&mut search, &mut points, true);
    step(&mut search, &mut points, false);
    assert!(search.next_update_scans(&[&points, &points]).is_err());
    // A plan kept for an update that then fails is not used by the next one: after these
    // moves, well past the skin, the lists must come from a scan.
    assert!(!search.next_update_scans(&[&points]).unwrap());
    assert!(search.update(&[&points, &points]).is_err());
    for p in points.iter_mut() {
        p.y += 0.05;
    }
    points[3].x += 0.07;
    search.update(&[&points]).unwrap();
    let expected = brute_force(&points, &points, radius, true, None).unwrap();
    assert_eq!(search.neighbors(a, a).unwrap(), &expected);
}

/// A refresh gives the lists of a search without a skin while a few particles fly far and
/// fast across a still lattice, near a static wall set, through many updates; it leaves
/// the grid unscanned until the fast ones are more than one in sixteen.
#[test]
fn a_few_fast_particles_refresh_the_lists_without_a_rescan() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(10, radius, 0.02);
    let (w, wall) = add_wall_square(&mut search, a, 10, -5.0);
    let check = |search: &NeighborSearch, points: &[Vec3]| {
        let fluid = brute_force(points, points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &fluid);
        let to_wall = brute_force(points, &wall, radius, false, None).unwrap();
        assert_eq!(search.neighbors(a, w).unwrap(), &to_wall);
        let from_wall = brute_force(&wall, points, radius, false, None).unwrap();
        assert_eq!(search.neighbors(w, a).unwrap(), &from_wall);
    };
    search.update(&[&points, &wall]).unwrap();
    check(&search, &points);
    // Fifty particles (one in twenty) cross the lattice 7 mm a step, down to the wall and
    // through each other's neighbourhoods, inside the box the first scan's grid covers.
    for step in 0..30 {
        for k in 0..50 {
            let i = k * 20 + 3;
            let dir = if k % 2 == 0 {
                Vec3::NEG_Y
            } else {
                Vec3::new(0.6, -0.8, 0.0)
            };
            points[i] += 0.007 * dir;
        }
        search.update(&[&points, &wall]).unwrap();
        check(&search, &points);
        assert_eq!(search.counts().rebuilds, 1, "step {step}");
    }
    assert_eq!(search.counts().refreshes, 29);
    // Seventy more fast ones: 120 of 1,000, over one in sixteen, so the grid is scanned.
    for k in 0..70 {
        points[k * 14 + 5].x += 0.012;
    }
    search.update(&[&points, &wall]).unwrap();
    check(&search, &points);
    assert_eq!(search.counts().rebuilds, 2);
}

/// In a sparse cloud, whose tables hash their cells, a refresh searches its fast particles in
/// the fluid's table and the walls' with one memo of bucket ranges: each table gets its own
/// ranges, and the lists are those of a search without a skin.
#[test]
fn a_refresh_of_hashed_tables_reads_each_table_s_own_ranges() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(8, radius, 0.02);
    // One particle far away: the box holds ~10¹¹ cells, so both tables hash.
    points.push(Vec3::splat(500.0));
    let (w, wall) = add_wall_square(&mut search, a, 8, -1.0);
    search.update(&[&points, &wall]).unwrap();
    for step in 0..10 {
        // Ten particles of the lowest layer (fewer than one in sixteen) sink 1.2 cm a step
        // towards the walls 5 cm below it.
        for k in 0..10 {
            points[k * 6].y -= 0.012;
        }
        search.update(&[&points, &wall]).unwrap();
        let fluid = brute_force(&points, &points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &fluid, "step {step}");
        let to_wall = brute_force(&points, &wall, radius, false, None).unwrap();
        assert_eq!(search.neighbors(a, w).unwrap(), &to_wall, "step {step}");
    }
    // From the first step on, the two largest moves (two of the ten, 1.2 cm each) add up to
    // more than the skin's 2 cm and each is past half of it, and nothing else has moved: a
    // refresh at every one of the ten updates, and no scan after the first.
    let counts = search.counts();
    assert_eq!((counts.refreshes, counts.rebuilds), (10, 1), "{counts:?}");
}

/// A fast particle that leaves the box of the last scan's grid, which a refresh searches,
/// makes the next update scan instead; the lists stay those of a search without a skin.
#[test]
fn a_fast_particle_leaving_the_scanned_box_makes_a_scan() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(6, radius, 0.02);
    search.update(&[&points]).unwrap();
    let mut left_at = None;
    for step in 0..20 {
        // 1.5 cm a step, past half the skin: fast from the first step on.
        points[0] -= Vec3::new(0.0, 0.015, 0.0);
        search.update(&[&points]).unwrap();
        let expected = brute_force(&points, &points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &expected, "step {step}");
        if search.counts().rebuilds > 1 {
            left_at = Some(step);
            break;
        }
    }
    // The lattice's lowest layer, y = 0, is where the grid's box begins, so the particle is
    // out of it from its first move. That move (1.5 cm) is within the skin's 2 cm: a filter.
    // The second takes it 3 cm from where it was binned: a refresh would be due, but the
    // particle is outside the box, so the update scans.
    assert_eq!(left_at, Some(1));
}

#[test]
fn bad_skins_are_errors_and_a_nan_position_is_caught_between_rebuilds() {
    let mut search = NeighborSearch::new(0.1).unwrap();
    for bad in [-0.01, f32::NAN, f32::INFINITY, 1e-5] {
        assert!(matches!(
            search.set_skin(bad),
            Err(SearchError::InvalidSkin { .. })
        ));
    }
    search.set_skin(0.01).unwrap();
    let a = search.add_set();
    search.enable_search(a, &[a]).unwrap();
    let mut points = vec![Vec3::ZERO, Vec3::X * 0.05];
    search.update(&[&points]).unwrap();
    points[1].y = f32::NAN;
    assert!(matches!(
        search.update(&[&points]),
        Err(SearchError::NonFinitePosition {
            set: 0,
            index: 1,
            ..
        })
    ));
    assert!(
        search.neighbors(a, a).is_err(),
        "no stale lists after a failed update"
    );
}

#[test]
fn tiny_radius_over_large_extent_is_a_clear_error() {
    let mut search = NeighborSearch::new(1e-30).unwrap();
    let a = search.add_set();
    search.enable_search(a, &[a]).unwrap();
    let err = search
        .update(&[&[Vec3::ZERO, Vec3::splat(1e30)]])
        .unwrap_err();
    assert!(matches!(err, SearchError::DomainTooLarge { .. }), "{err}");
}

#[test]
fn pair_filter_from_csr_is_symmetric() {
    // One-directional adjacency 0 → 1, 1 → 2.
    let f = PairFilter::from_csr(&[0, 1, 2, 2], &[1, 2]).unwrap();
    assert!(f.contains(1, 0) && f.contains(2, 1) && !f.contains(0, 2));
    assert_eq!(f.pair_count(), 2);
}

#[test]
fn remap_indices_follows_the_permutation() {
    let p = Permutation::from_new_to_old(vec![2, 0, 1]).unwrap();
    let mut springs = vec![0u32, 2];
    p.remap_indices(&mut springs).unwrap();
    assert_eq!(springs, vec![1, 0]);
    assert!(p.remap_indices(&mut [5]).is_err());
}

#[test]
fn a_skin_that_rescans_at_most_updates_gives_way_to_bare_scans_then_returns() {
    let radius = 0.1;
    let (mut search, a, mut points) = skin_lattice(8, radius, 0.02);
    let mut update = |points: &[Vec3]| {
        search.update(&[points]).unwrap();
        let expected = brute_force(points, points, radius, true, None).unwrap();
        assert_eq!(search.neighbors(a, a).unwrap(), &expected);
        search.counts().rebuilds
    };
    // Every update moves every particle 15 mm, past the 20 mm skin with the next-largest
    // move, and past half of it, too many for a refresh: the first six updates rescan, then
    // 32 bare scans follow (one scan each, as without a skin), then the skin is back: small
    // moves reuse its candidates.
    let mut rebuilds = 0;
    for step in 0..6 {
        for (k, p) in points.iter_mut().enumerate() {
            p.z += if (k + step) % 2 == 0 { 0.015 } else { -0.015 };
        }
        rebuilds = update(&points);
        assert_eq!(rebuilds, step as u64 + 1);
    }
    for _ in 0..32 {
        for p in &mut points {
            p.x += 1e-4;
        }
        rebuilds = update(&points);
    }
    assert_eq!(rebuilds, 6 + 32, "bare scans scan on every update");
    // Back to the skin: one scan, then small moves are filtered without scanning.
    for p in &mut points {
        p.x += 1e-4;
    }
    assert_eq!(update(&points), rebuilds + 1);
    for _ in 0..5 {
        for p in &mut points {
            p.x += 1e-3;
        }
        assert_eq!(update(&points), rebuilds + 1);
    }
}

/// A refresh over three sets as the coupled solver has them (fluid, a body with its springs
/// filtered out, static walls; fluid and body search all three, walls search the fluid):
/// every list equals a search without a skin while a few fluid particles fly through the
/// body and the rest drift. A fast body particle, a target of the fluid's direct search,
/// makes the next update a rescan instead.
#[test]
fn refreshes_across_fluid_body_and_walls_equal_a_search_without_a_skin() {
    let radius = 0.1;
    let lattice = |side: usize, origin: Vec3| -> Vec<Vec3> {
        (0..side * side * side)
            .map(|i| {
                let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
                origin + Vec3::new(x as f32, y as f32, z as f32) * 0.05
            })
            .collect()
    };
    let mut fluid = lattice(9, Vec3::ZERO);
    let mut body = lattice(4, Vec3::new(0.13, 0.46, 0.13));
    let wall: Vec<Vec3> = (0..144)
        .map(|k| Vec3::new((k % 12) as f32, -1.0, (k / 12) as f32) * 0.05)
        .collect();
    let make = |skin: f32| {
        let mut search = NeighborSearch::new(radius).unwrap();
        search.set_skin(skin).unwrap();
        let ids = [search.add_set(), search.add_set(), search.add_set()];
        search.enable_search(ids[0], &ids).unwrap();
        search.enable_search(ids[1], &ids).unwrap();
        search.enable_search(ids[2], &ids[..1]).unwrap();
        search
            .set_pair_filter(ids[1], random_filter(body.len(), 7))
            .unwrap();
        (search, ids)
    };
    let (mut with_skin, ids) = make(0.02);
    let (mut without, _) = make(0.0);
    let mut step = |fluid: &[Vec3], body: &[Vec3]| {
        with_skin.update(&[fluid, body, &wall]).unwrap();
        without.update(&[fluid, body, &wall]).unwrap();
        for q in 0..3 {
            for t in 0..3 {
                if let Ok(expected) = without.neighbors(ids[q], ids[t]) {
                    assert_eq!(
                        with_skin.neighbors(ids[q], ids[t]).unwrap(),
                        expected,
                        "({q}, {t})"
                    );
                }
            }
        }
        with_skin.counts()
    };
    let mut counts = step(&fluid, &body);
    // Twenty of the 729 fluid particles rise 8 mm a step, through the body; everything else,
    // body included, drifts 0.5 mm a step.
    for _ in 0..12 {
        for (i, p) in fluid.iter_mut().enumerate() {
            p.x += 0.0005;
            if i % 37 == 5 {
                p.y += 0.008;
            }
        }
        for p in &mut body {
            p.z += 0.0005;
        }
        counts = step(&fluid, &body);
    }
    // The skin is 20 mm, so the budget is just under 20 mm and a particle is fast from 10 mm.
    // The risers move 8.02 mm a step: after one step the two largest moves add up to 16 mm
    // (a filter); from the second on, past the budget, with only those 20 fast (the drift
    // reaches 6 mm by the twelfth step) and 20 of 937 particles under one in sixteen: a
    // refresh at each of the steps 2 to 12.
    assert_eq!(counts.rebuilds, 1);
    assert_eq!(counts.refreshes, 11, "{counts:?}");
    // One body particle jumps: the fluid searches the body directly, so a rescan.
    body[3].y += 0.015;
    let after = step(&fluid, &body);
    assert_eq!(after.rebuilds, 2);
    assert_eq!(after.refreshes, counts.refreshes);
}

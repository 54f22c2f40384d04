//! The family's overshoots apart by load: the moves that passed their
//! target where the motor's load helps the move, and the others. Where a
//! load helps, a tick of drive past the dead-zone already drives the rotor
//! towards the load's share of the top speed (docs/reproduction.md §5).

use serde::Serialize;

/// The moves (steps and profiled moves) that missed the overshoot target,
/// apart by whether the motor's load helps the move
/// ([`super::family::Member::load_aids`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct OvershootByLoad {
    pub aided: MovesMissed,
    pub others: MovesMissed,
}

/// Moves, and how many of them missed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct MovesMissed {
    pub missed: usize,
    pub moves: usize,
}

impl MovesMissed {
    fn plus(self, other: MovesMissed) -> MovesMissed {
        MovesMissed {
            missed: self.missed + other.missed,
            moves: self.moves + other.moves,
        }
    }
}

impl OvershootByLoad {
    /// Both counts together (of runs from several starts).
    pub fn plus(self, other: OvershootByLoad) -> OvershootByLoad {
        OvershootByLoad {
            aided: self.aided.plus(other.aided),
            others: self.others.plus(other.others),
        }
    }

    pub(super) fn count(&mut self, aided: bool, missed: bool) {
        let moves = if aided {
            &mut self.aided
        } else {
            &mut self.others
        };
        moves.moves += 1;
        moves.missed += usize::from(missed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_move_counts_on_its_side_and_sums_add_both() {
        let mut by_load = OvershootByLoad::default();
        by_load.count(true, true);
        by_load.count(true, false);
        by_load.count(false, false);
        let counted = |missed, moves| MovesMissed { missed, moves };
        assert_eq!(by_load.aided, counted(1, 2));
        assert_eq!(by_load.others, counted(0, 1));
        let twice = by_load.plus(by_load);
        assert_eq!(twice.aided, counted(2, 4));
        assert_eq!(twice.others, counted(0, 2));
    }
}

//! Algebraic loops: cycles of the signal graph that pass through no
//! integrator. They have no physical delay, so the compiler cannot simply
//! order them; they are found here, named, and handed on to be solved
//! deliberately (exactly when linear, by Newton's method otherwise).

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;

use crate::kind::Linearity;
use crate::model::{AlgebraicLoop, Element, ElementId};

/// The graph of instantaneous dependencies: an edge source → consumer for
/// every input of a non-state element. Integrator and time-base inputs are
/// cut, because their outputs do not change instantly with their inputs.
pub(crate) fn algebraic_graph(elements: &[Element]) -> DiGraph<(), ()> {
    let mut g = DiGraph::<(), ()>::with_capacity(elements.len(), elements.len() * 2);
    for _ in elements {
        g.add_node(());
    }
    for (i, e) in elements.iter().enumerate() {
        if e.kind().is_state() || e.kind().is_switched() {
            continue;
        }
        for s in e.part.sources() {
            g.add_edge((s.index() as u32).into(), (i as u32).into(), ());
        }
    }
    g
}

pub(crate) fn find_loops(elements: &[Element]) -> Vec<AlgebraicLoop> {
    let g = algebraic_graph(elements);
    let mut loops = Vec::new();
    for scc in tarjan_scc(&g) {
        let is_loop = scc.len() > 1 || g.contains_edge(scc[0], scc[0]);
        if !is_loop {
            continue;
        }
        let mut members: Vec<ElementId> = scc.iter().map(|n| ElementId(n.index() as u32)).collect();
        members.sort();
        let linear = members
            .iter()
            .all(|m| elements[m.index()].kind().linearity() == Linearity::Linear);
        let cycle = one_cycle(&g, &members);
        loops.push(AlgebraicLoop {
            members,
            cycle,
            linear,
        });
    }
    loops.sort_by_key(|l| l.members[0]);
    loops
}

/// A shortest cycle through the smallest member, by breadth-first search
/// restricted to the component.
fn one_cycle(g: &DiGraph<(), ()>, members: &[ElementId]) -> Vec<ElementId> {
    let start = members[0];
    let in_scc = |n: usize| members.binary_search(&ElementId(n as u32)).is_ok();
    let mut prev = vec![usize::MAX; g.node_count()];
    let mut queue = std::collections::VecDeque::new();
    queue.push_back(start.index());
    while let Some(n) = queue.pop_front() {
        for m in g.neighbors((n as u32).into()) {
            let m = m.index();
            if !in_scc(m) {
                continue;
            }
            if m == start.index() {
                let mut path = vec![n];
                let mut cur = n;
                while cur != start.index() {
                    cur = prev[cur];
                    path.push(cur);
                }
                path.reverse();
                return path.into_iter().map(|i| ElementId(i as u32)).collect();
            }
            if prev[m] == usize::MAX {
                prev[m] = n;
                queue.push_back(m);
            }
        }
    }
    members.to_vec()
}

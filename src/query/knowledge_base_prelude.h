#pragma once

// The Prolog side of KnowledgeBase: module percas_kb, loaded once per
// process. Its predicates take the knowledge base's module M as their first
// argument; percas_kb_init/3 gives M its fact predicates and the library
// rules (detect/2, on/2, next_to/2, distance/3, confidence/4, left_of/3,
// right_of/3, inside/2, in_place/2, misplaced/2, missing/1) as thin
// clauses calling in here, so that user rules in M may extend them.
// Entry points never throw: an error comes back as a message string.
namespace percas::prolog {

inline constexpr const char* kPrelude = R"prolog(
:- module(percas_kb, [percas_kb_init/3, percas_kb_ask/7, percas_kb_load/4,
                      percas_kb_forget/2, percas_kb_examined/1, percas_kb_geometry/3]).

% The geometry's constants, set from C++ (percas/query/spatial_relation.h)
% when the prelude loads, so that both front ends answer alike.
:- dynamic next_to_distance/1, support_gap/1, beside_margin/1.
percas_kb_geometry(NextTo, Gap, Margin) :-
    retractall(next_to_distance(_)), assertz(next_to_distance(NextTo)),
    retractall(support_gap(_)), assertz(support_gap(Gap)),
    retractall(beside_margin(_)), assertz(beside_margin(Margin)).

percas_kb_init(M, Keys, Domains) :-
    forall(member(P, [object/1, state/2, seen/2, first_seen/2, pose/4, extent/2, attribute/6,
                      by_state/4, percas_key/1, percas_value/2, location/2,
                      region/4, expected/3]),
           dynamic(M:P)),
    forall(member(K, Keys), (dynamic(M:K/2), assertz(M:percas_key(K)))),
    forall(member(K-Vs, Domains), forall(member(V, Vs), assertz(M:percas_value(K, V)))),
    forall(library_rule(M, Head, Body), assertz(M:(Head :- Body))).

library_rule(M, detect(E, Os), percas_kb:detect(M, E, Os)).
library_rule(M, on(O, S), percas_kb:on(M, O, S)).
library_rule(M, next_to(A, B), percas_kb:next_to(M, A, B)).
library_rule(M, distance(A, B, D), percas_kb:distance(M, A, B, D)).
library_rule(M, left_of(A, B, V), percas_kb:beside(M, left, A, B, V)).
library_rule(M, right_of(A, B, V), percas_kb:beside(M, right, A, B, V)).
library_rule(M, left_of(A, B), percas_kb:beside_sensor(M, left, A, B)).
library_rule(M, right_of(A, B), percas_kb:beside_sensor(M, right, A, B)).
library_rule(M, inside(O, R), percas_kb:inside(M, O, R)).
library_rule(M, in_place(E, O), percas_kb:expected_match(M, E, O, true)).
library_rule(M, misplaced(E, O), percas_kb:misplaced(M, E, O)).
library_rule(M, missing(E), percas_kb:missing(M, E)).
library_rule(M, confidence(O, K, V, C), M:attribute(O, K, V, C, _, _)).

% --- detect(+Evidence, -Objects) --------------------------------------------
% Evidence: a list of Key:Value, not(Key:Value), Key < N (=<, >, >=, =:=,
% =\=) and state:S (present by default; any). The same semantics as the
% JSON front end: every evidence holds for some value the object has, "not"
% for none of them.
detect(M, Evidence, Objects) :-
    must_be(list, Evidence),
    split_states(Evidence, States0, Goals0),
    states_of(States0, States),
    maplist(check_evidence(M), Goals0),
    generator_first(Goals0, Goals),
    findall(O, match(M, Goals, States, O), L),
    list_to_set(L, Objects).

split_states([], [], []).
split_states([E|T], Ss, Gs) :-
    (   nonvar(E), E = state:S
    ->  Ss = [S|Ss1], split_states(T, Ss1, Gs)
    ;   Gs = [E|Gs1], split_states(T, Ss, Gs1)
    ).

states_of([], [present]) :- !.
states_of(Ss, any) :- memberchk(any, Ss), !.
states_of(Ss, Ss) :-
    forall(member(S, Ss),
           (   memberchk(S, [present, occluded, gone])
           ->  true
           ;   percas_throw('detect/2: state ~q (expected present, occluded, gone or any)', [S])
           )).

check_evidence(M, E) :-
    (   evidence_key(E, K)
    ->  true
    ;   percas_throw('detect/2: ~q is not an evidence (expected Key:Value, not(Key:Value) or Key < Number)', [E])
    ),
    (   M:percas_key(K)
    ->  true
    ;   findall(X, M:percas_key(X), Xs), atomic_list_concat(Xs, ', ', Known),
        percas_throw('detect/2: unknown attribute \'~w\' (known: ~w)', [K, Known])
    ),
    check_value(M, E).

evidence_key(E, _) :- var(E), !, fail.
evidence_key(not(E), K) :- !, evidence_key(E, K), E = _:_.
evidence_key(K:_, K) :- !, atom(K).
evidence_key(E, K) :- compound(E), E =.. [Op, K, N], comparison(Op), atom(K), number(N).

comparison(<). comparison(=<). comparison(>). comparison(>=). comparison(=:=). comparison(=\=).

check_value(M, not(E)) :- !, check_value(M, E).
check_value(M, K:V) :- !,
    (   \+ M:percas_value(K, _) -> true          % an open domain (region names)
    ;   M:percas_value(K, V) -> true
    ;   findall(X, M:percas_value(K, X), Xs), atomic_list_concat(Xs, ', ', Known),
        percas_throw('detect/2: ~w: unknown value \'~w\' (one of ~w)', [K, V, Known])
    ).
check_value(_, _).

% An equality evidence, if there is one, drives: its facts are indexed on
% the value, so only the objects having it are examined.
generator_first(Gs, [K:V|Rest]) :- select(K:V, Gs, Rest), !.
generator_first(Gs, Gs).

match(M, [K:V|Rest], any, O) :- !,
    G =.. [K, O, V], M:G, examined, holds_all(M, O, Rest).
match(M, [K:V|Rest], States, O) :- !,
    % by_state/4 is indexed on key, value and state together: only the
    % objects in a state asked are examined, not every one with the value
    member(S, States), M:by_state(K, V, S, O),
    examined, holds_all(M, O, Rest).
match(M, Goals, States, O) :-
    M:object(O), in_state(M, O, States), examined, holds_all(M, O, Goals).

examined :- flag(percas_examined, N, N + 1).
percas_kb_examined(N) :- flag(percas_examined, N, N).

in_state(_, _, any) :- !.
in_state(M, O, States) :- M:state(O, S), memberchk(S, States), !.

holds_all(M, O, Gs) :- forall(member(G, Gs), holds(M, O, G)).

holds(M, O, not(K:V)) :- !, G =.. [K, O, V], \+ M:G.
holds(M, O, K:V) :- !, G =.. [K, O, V], \+ \+ M:G.
holds(M, O, E) :-
    E =.. [Op, K, N], G =.. [K, O, X],
    M:G, number(X), C =.. [Op, X, N], call(C), !.

% --- spatial relations ------------------------------------------------------
distance(M, A, B, D) :-
    M:pose(A, F, [XA, YA, ZA], _), F \== '',
    M:pose(B, F, [XB, YB, ZB], _), A \== B,
    D is sqrt((XA - XB) * (XA - XB) + (YA - YB) * (YA - YB) + (ZA - ZB) * (ZA - ZB)).

next_to(M, A, B) :- next_to_distance(Max), distance(M, A, B, D), D =< Max.

% On a support: the semantic location the object was seen at, or a
% remembered object whose top its bottom rests on.
on(M, O, S) :- M:location(O, S).
on(M, O, S) :- supports(M, S, O).

% The geometry of percas/query/spatial_relation.cc, on [X, Y, Z] lists.
up(sensor, [0, -1, 0]) :- !.
up(_, [0, 0, 1]).

dot([A, B, C], [D, E, F], X) :- X is A * D + B * E + C * F.
minus([A, B, C], [D, E, F], [X, Y, Z]) :- X is A - D, Y is B - E, Z is C - F.
cross([A, B, C], [D, E, F], [X, Y, Z]) :- X is B * F - C * E, Y is C * D - A * F, Z is A * E - B * D.
norm(V, N) :- dot(V, V, S), N is sqrt(S).
% V without its component along the unit vector U.
across(V, U, W) :- dot(V, U, K), U = [A, B, C], minus(V, [K * A, K * B, K * C], W).

same_frame(M, A, B, F, PA, PB) :-
    M:pose(A, F, PA, _), F \== '', M:pose(B, F, PB, _), A \== B.

supports(M, Below, Above) :-
    same_frame(M, Above, Below, F, PA, PB),
    M:extent(Above, [_, _, HA]), M:extent(Below, [XB, _, HB]), HA > 0, HB > 0,
    up(F, U), dot(PA, U, ZA), dot(PB, U, ZB),
    support_gap(Gap), abs((ZA - HA / 2) - (ZB + HB / 2)) =< Gap,
    minus(PA, PB, D), across(D, U, H), norm(H, Horizontal), Horizontal =< XB / 2.

% A left (right) of B as seen from V: A in front of the viewer and beyond
% the margin across the horizontal line of sight to B.
beside(M, Side, A, B, V) :-
    same_frame(M, A, B, F, PA, PB),
    up(F, U), minus(PB, V, S0), across(S0, U, S), norm(S, L), L > 1.0e-9,
    minus(PA, V, AV), dot(AV, S, Ahead), Ahead > 0,
    minus(PA, PB, D), cross(S, D, C), dot(C, U, CU), Offset is CU / L,
    beside_margin(Margin),
    (   Side == left -> Offset > Margin ; Offset < -Margin ).

% Objects in the sensor frame, seen from the sensor.
beside_sensor(M, Side, A, B) :- M:pose(B, sensor, _, _), beside(M, Side, A, B, [0, 0, 0]).

inside(M, O, R) :-
    M:pose(O, world, [X, Y, Z], _), M:region(R, [CX, CY, CZ], [SX, SY, SZ], Yaw),
    DX is X - CX, DY is Y - CY,
    abs(cos(Yaw) * DX + sin(Yaw) * DY) =< SX / 2,
    abs(-sin(Yaw) * DX + cos(Yaw) * DY) =< SY / 2,
    abs(Z - CZ) =< SZ / 2.

% --- expectations: the semantic map's expected objects ----------------------
% As CheckExpectations: among present and occluded objects, in the region
% by the world pose, else by the location attribute.
expected_match(M, E, O, InPlace) :-
    M:expected(E, R, Evidence),
    detect(M, [state:present, state:occluded|Evidence], Os), member(O, Os),
    (   in_region(M, O, R) -> InPlace = true ; InPlace = false ).

in_region(M, O, R) :- M:pose(O, world, _, _), !, inside(M, O, R).
in_region(M, O, R) :- M:location(O, R).

misplaced(M, E, O) :-
    M:expected(E, _, _), \+ expected_match(M, E, _, true), expected_match(M, E, O, false).

missing(M, E) :- M:expected(E, _, _), \+ expected_match(M, E, _, _).

% --- entry points: errors come back as a message, never as an exception ----
percas_kb_ask(M, Text, Max, Limit, Names, Rows, Error) :-
    flag(percas_examined, _, 0),
    catch(ask(M, Text, Max, Limit, Names, Rows), E, (message(E, Error), Names = [], Rows = [])),
    ( var(Error) -> Error = '' ; true ).

ask(M, Text, Max, Limit, Names, Rows) :-
    catch(term_string(Goal, Text, [variable_names(Bindings)]), error(syntax_error(W), Where),
          throw(error(syntax_error(W), at(goal, Where)))),
    (   var(Goal) -> percas_throw('the goal is a variable', []) ; true ),
    names_values(Bindings, Names, Values),
    findall(Values, limit(Max, bounded(M:Goal, Limit)), Rows).

names_values([], [], []).
names_values([N = V|T], [N|Ns], [V|Vs]) :- names_values(T, Ns, Vs).

bounded(G, Limit) :-
    call_with_inference_limit(G, Limit, R),
    (   R == inference_limit_exceeded
    ->  percas_throw('the goal did not finish within ~D inferences (a recursive rule without a base case?)', [Limit])
    ;   true
    ).

% Text: the rules (a file's, read by the caller); Origin names them in
% messages. Every term is read before any is added, so rules with a syntax
% error add nothing.
percas_kb_load(M, Text, Origin, Error) :-
    catch(load(M, Text, Origin), E, message(E, Error)),
    ( var(Error) -> Error = '' ; true ).

load(M, Text, Origin) :-
    setup_call_cleanup(open_string(Text, S), read_terms(S, Origin, Terms), close(S)),
    maplist(add(M), Terms).

read_terms(S, Origin, Terms) :-
    catch(read_term(S, T, []), error(syntax_error(W), Where),
          throw(error(syntax_error(W), at(Origin, Where)))),
    (   T == end_of_file -> Terms = []
    ;   Terms = [T|Rest], read_terms(S, Origin, Rest)
    ).

add(M, (:- G)) :- !, M:G.
add(M, T) :-
    expand_term(T, X),
    (   is_list(X) -> forall(member(C, X), assertz(M:C)) ; assertz(M:X) ).

percas_kb_forget(M, O) :-
    retractall(M:object(O)), retractall(M:state(O, _)), retractall(M:seen(O, _)),
    retractall(M:first_seen(O, _)), retractall(M:pose(O, _, _, _)), retractall(M:extent(O, _)),
    retractall(M:attribute(O, _, _, _, _, _)), retractall(M:by_state(_, _, _, O)),
    forall(M:percas_key(K), (G =.. [K, O, _], retractall(M:G))).

percas_throw(Format, Args) :-
    format(string(S), Format, Args),
    throw(percas_error(S)).

message(percas_error(S), S) :- !.
message(error(existence_error(procedure, PI0), _), S) :- !,
    ( PI0 = _:PI -> true ; PI = PI0 ),
    format(string(S), 'unknown predicate ~w (no fact or rule defines it)', [PI]).
message(error(syntax_error(W), at(Origin, Where)), S) :- !,
    position(Where, L, C),
    '$messages':translate_message(error(syntax_error(W), _), Lines, []),
    lines_text(Lines, Text0),
    % translate_message leads with the context it was given; ours is the origin
    split_string(Text0, "\n", " ", [First|_]),
    format(string(S), '~w:~w:~w: ~w', [Origin, L, C, First]).
message(E, S) :-
    catch(( '$messages':translate_message(E, Lines, []), lines_text(Lines, S) ),
          _, format(string(S), '~q', [E])).

position(stream(_, L, C, _), L, C) :- !.
position(file(_, L, C, _), L, C) :- !.
position(string(_, Char), 1, Char) :- !.
position(_, '?', '?').

lines_text(Lines, S) :-
    with_output_to(string(S0), print_message_lines(current_output, '', Lines)),
    split_string(S0, "", " \n", [S1]),
    atomic_list_concat(Parts, '\n', S1), atomic_list_concat(Parts, ' ', A),
    atom_string(A, S).
)prolog";

}  // namespace percas::prolog

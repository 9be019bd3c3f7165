"""Exploration: the robot builds the behavioral graph of a building by itself (paper §I, §IV-B).

From an office, with its own behaviors and perception only, the robot tries every behavior that the
paper's kind of building allows at every place it has found (leave an office left and right, follow
the corridor to the next decision point, enter the offices whose pictures it passed, cross halls and
change corridors each way), records each activation as a triplet ``<place | behavior | place>`` in a
:class:`agent.guided.GraphRecorder`, and writes the picture of every new place into its lmpd memory.
To reach the next untried behavior it plans on the graph built so far and runs that plan with the
vision-only :class:`agent.executor.Executor`.  It decides from camera images, its own commands and
what it has built; it never sees a pose or the true graph (it gets a :class:`agent.observation.Body`).

How it recognises places (all from images):

* a decision point along a corridor is where a picture passes out of view at the side (the executor's
  stop rule, with "some picture" for "the target's picture"); the picture's side says on which side
  of travel its office lies; a second picture then near the other edge is a facing door (one point);
* a picture is known when at least two of the views in which it was tracked name the same memory
  place, more than the views that name none (``_recognised``); else a picture passed at the side is
  looked at face on, and one still not recognised is written as a new place ``L<n>``;
* a hall mouth is where ``pd`` says hall steadily; its own picture hangs on the far wall, and is named
  from the views in which it was tracked on the way in; a known hall's picture passed at the side is
  not an office door;
* an io that says it is in an office is checked by looking round (``_in_office``);
* a hall mouth's exits: every exit's picture hangs on the wall facing it, so the first time it reaches
  a mouth the robot turns on the spot to look at the side walls and the far one (``_survey_hall``)
  and tries only the ch behaviors whose exits are there;
* a junction arrival is a big picture straight ahead (wall ahead), approached from afar.  A junction
  picture on the right-hand wall (the corridor goes on) looks like an office door's; re-labelling a
  door point whose office cannot be entered as a junction (``RELABEL_JUNCTIONS``) is off, because
  ``io`` fails often enough that real offices were re-labelled;
* a dead end is a corridor where ``cf`` stops making progress with no picture passed; the robot then
  turns round on the spot (the one scripted motion: own commanded rotation, no pose) and follows the
  corridor until it recognises a picture (re-localisation);
* the start office's picture: right after leaving the start office the first time, the robot goes on
  a metre, turns round and follows the corridor back until a picture passes on the door's side; that
  one, written first, names the start office (``_meet_start_picture``; 11 of the 12 val buildings).
* a door point without an office: a hall's picture that passes at the side on the way into the hall
  makes a door point as an office's does; when every io from one has been tried and none entered an
  office, it is cut out of the finished graph and its cf in and out joined (``_cut_doorless``), and
  as soon as its picture is known as a hall mouth's it is dropped and the cf into it tried again
  (``_drop_doorless``), which now passes the picture and reaches the mouth.  A picture that leaves
  the view at the side is checked first: the cf peeks on HALL_PEEK_M, and where pd says hall there
  the picture was a hall side wall's, and the cf goes on into the hall (HALL_SIDE_CHECK).
* facing doors seen as two door points (their pictures hang on opposite sides of them, so they pass
  out of view 1.7 m apart): each io measures by odometry how far its door was, and a cf between two
  such points whose doors come out within the graph's 0.75 m makes them one (``_merge_facing``; on one
  side: one door whose picture was written twice, and one office).
* doors close together seen as one point, or as two in the order of their pictures: a point whose
  two doors odometry puts SPLIT_M (0.9 m) or more apart becomes two in door order, and two points
  whose doors come in the other order are swapped (``_split_facing``, SPLIT_FACING); the cf between
  the pair is ``same_stop`` (one stop serves both).
* a door passed without its picture seen: the cf from the point before ends at the point after, as
  a later cf from the skipped door does; the longer of two such cf (own odometry) is made to end at
  the other's start (``_skipped_door``, SKIPPED_DOOR).
* after an oo the robot stands past the pictures that hang close ahead of it at the side, which
  would never pass in view: the cf from there first backs ``BACK_AFTER_OO_M`` along the corridor.
* a picture named as one it cannot be is written as a new one (``Sighting.fresh``): the cf's start's
  own picture passing far into the cf (MARK_PASS_M), a known hall mouth whose survey finds other
  exits (HALL_EXITS_CHECK), a door's picture that only frontal views name, as a hall mouth's
  (HALL_NAMED_DOOR_NEW), and a picture that passes heading otherwise than the one it was named as
  did (COMPASS: the heading from the robot's own commanded turns, ``Gyro``).
* a facing picture that nothing names, at a door point known by its passing picture that holds one
  picture on that side already, is taken for that one (FACING_KNOWN), not written again.
* facing doors (both doors of one point measured by io odometry within OIO_GAP_M): each office
  tries oio into the other; one that ends in an office having crossed the corridor straight (its own
  commands integrated in the compass's frame, ``TrackOdometer``) records the facing one (OIO).
* a door point with no way on (every io failed, no cf out left to try) is dropped and its picture
  ignored (DROP_DEAD_ENDS); a cf after an oo that ends where the other direction of the same door
  leads records nothing: the oo went the other way (OTHER_WAY_OUT).
* the finished graph is completed from each corridor's one order of doors (CORRIDOR_ORDER,
  :mod:`agent.corridor_order`): the other direction re-routes a cf that skipped doors and supplies a
  cf this direction never followed; an io never tried where one known office's picture passed is
  added (INFER_UNTRIED_IO).  Such edges are marked ``inferred``.
* a picture written under two names (missed as it passed, written anew) is made one place again
  in the finished graph and memory, by the agreement of the two names' keys (PICTURE_MERGE,
  :mod:`agent.picture_merge`).

Names: offices ``office-L3`` (by the picture beside their door), door points ``door-L3-left``
(the door of ``office-L3`` on the robot's left), hall mouths and junction arrivals by their picture
(``L7``, which is also the memory place, as :func:`agent.executor.marks` expects), corridor starts
``start-<n>``; the start office is ``office-start`` until the robot learns which picture is its own.
:mod:`agent.graph_score` maps them to ground-truth places through the simulator's record of which
picture was in view when each ``L<n>`` was written.

Budgets: at most ``max_activations`` activations and ``max_steps`` control steps per building; every
(place, behavior) is tried at most ``TRIES`` times; what is left untried is reported, not retried.
When no known way leads to what is left, the robot walks: up to ``MAX_WANDERS`` behaviors picked at
random where it stands, recorded as any other, which can open new ways.
"""
from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Callable, Sequence

import networkx as nx
import numpy as np

from agent.corridor_order import (OTHER_SIDE, fill_reverse, infer_known_io, infer_offices, infer_untried_io,
                                  reach_islands, repair_skips)
from agent.executor import CF_EDGE_AFTER_M, Executor, image_changed
from agent.ground_truth import MERGE_DISTANCE
from agent.guided import GraphRecorder
from agent.observation import Body, Observation
from agent.perception import LandmarkMemory, PlaceDetector
from agent.perception_models import FOV_DEG, PICTURE_PROB
from agent.picture_merge import MIN_COS, keys_agreement, merge_pictures, same_pictures, twice_written

START = "start"                     # the key of the start office until its picture is known
OBJ_MIN = PICTURE_PROB              # sigmoid(objectness) of a region that shows a picture
EDGE_COLUMNS = 2                    # as the executor: the outer columns where a passing picture leaves the view
TRACK_MIN_FRAMES = 3                # a picture tracked at least this long before it counts as passed
AHEAD_REGIONS = 6                   # a picture straight ahead this big (regions over OBJ_MIN): wall ahead
AHEAD_COLUMNS = (3, 6)              # "straight ahead": the picture's column in this range
AHEAD_FRAMES = 8                    # ... tracked this long, growing from half that size (approached, not faced)
PD_WINDOW, PD_NEED = 5, 4
CF_LIMIT = 350                      # control steps of one open-ended cf
NO_PROGRESS_STEPS = 25
WRITE_VIEWS = 4                     # views of a new picture written to the memory
NAME_VOTES = 2                      # views that must name a known picture (see _recognised)
TRIES = 2
RELABEL_JUNCTIONS = False           # off: io fails often enough that offices were re-labelled junctions
MAX_WANDERS = 30                    # walks to find a way to untried behaviors that the graph cannot reach yet
WANDER_SEED = 0                     # the walks pick their behaviors at random (seeded: runs repeat)
TURN_OMEGA = 1.0                    # rad/s of the scripted turns
CONTROL_DT = 0.1
DOOR_ON_M = CF_EDGE_AFTER_M         # metres on after a door's picture passed (see Explorer._cf_on)
LOOK_AHEAD_M = 1.3                  # a passing picture is this far ahead when it leaves the view
LOOK_SPEED = 0.5                    # m/s of the scripted look's straight moves
LOOK_ANGLES = (-0.2, 0.0, 0.2)      # rad about facing the wall: the frontal views written for a new picture
LOOK_BACK_M = 0.5                   # back away from the wall first: at ~1.5 m frontal views of one picture
                                    # score 7-17 against its keys, other pictures below 2.1 (unknown: 5.6)
# The hall survey (Explorer._survey_hall).  Every hall exit has its picture on the wall facing it, so
# from a mouth a picture on the right-hand wall means an exit on the left and vice versa; the far
# wall's picture hangs centred unless an exit opens there (then 1.8 m to its right, 11-15 deg off the
# robot's heading).  From where cf stops at a mouth, left-wall pictures lie 25-80 deg to the left and
# right-wall ones 35-95 deg to the right (directions to the robot's heading, from the picture's image
# column).  Those windows leave out the entrance wall's own picture (>= 100 deg left) and pictures in
# the corridor beyond a far exit (< 10 deg).  Measured from 180 mouth poses of 20 val buildings
# (3 depths, heading sd 4 deg): 174 exact, 6 with an extra ch kept, none with an exit dropped.
SURVEY_RIGHT_DEG = (-60, -70, -80)      # headings of the looks at the right-hand wall (left positive)
SURVEY_LEFT_DEG = (40, 50, 60)
SURVEY_FAR_DEG = (-10, 0, 10)
RIGHT_WALL_DEG = (-95, -35)             # where a right-hand wall's picture lies from the mouth
LEFT_WALL_DEG = (25, 80)
FAR_CENTRED_DEG = 7.0                   # a picture within this of straight ahead: centred, no exit there
# An io that says it is in is checked by looking round (Explorer._in_office): pd on CHECK_HEADINGS headings
# 45 deg apart.  From 48 office poses of 8 val buildings 6-7 of the 8 views said office, from 81 corridor
# and hall poses 0-1 did (benchmarks/office_check.py; a hall or corridor wall seen at arm's length is what
# makes io's own pd stop wrong).
CHECK_HEADINGS = 8
CHECK_OFFICE_NEED = 4
# The start office's picture (Explorer._meet_start_picture).  After the first oo it hangs 0.6-2.4 m behind
# the robot on the door's side, 0.5-0.9 m off (the 12 val buildings): the robot goes on START_ON_M, so
# that the picture is in view once it has turned round, and follows the corridor back until a picture
# passes on the door's side, within START_CF_STEPS control steps (farther is another office's).
START_ON_M = 1.0
START_CF_STEPS = 120
MEET_START = True                   # off: the start office's picture is met like any other, later
# A hall mouth's picture hangs on the far wall, centred or 11-15 deg to the right (see SURVEY_RIGHT_DEG);
# the side walls' pictures lie 25 deg or more off (FOV 75 deg over the lmpd grid's 10 columns: 7.5 deg each).
# At 72 mouth poses of 8 val buildings it picked the mouth's own picture 54 times, another's never, none 18
# times; the most picture-like region: own 54, another's 4, none 14 (benchmarks/hall_pictures.py).  It
# explored val 500000-500011 no better (precision 76.9 -> 76.4%, recall 58.6 -> 57.9%, with hall
# relocalisations turning a quarter up to 8 times) while door points followed by one were merged
# (MERGE_DOOR_POINTS); without those merges (session 19), alone: precision 79.2 -> 80.9%, recall 71.3%
# both ways, 166 -> 155 activations (470 right of 581 learned edges against 469 of 592).  On the 20
# eval buildings 84.2 / 74.4% -> 87.7 / 71.1%, but 2 of them stopped lost early (1000000 after 45
# activations, 1000008 after 22): a relocalising cf into a hall then had a sighting only with a picture
# near straight ahead, and four hall ends without one are "lost".  Session 20: relocalising, a hall
# without a far picture is named by its most picture-like region (_open_cf's ``lost``), a guess as
# before: eval 87.3 / 75.8% (818 of 937, 800 of 1056), 1000000 and 1000008 no longer lost.
FAR_PICTURE = True                  # on: name a hall mouth by _far_picture, not the most picture-like region
FAR_COLUMNS = 2.7                   # ~20 deg: the far picture's columns' centre from the image's middle
FAR_LOOK_RAD = (0.0, -0.1, 0.1)     # views on the spot for naming it (whole 0.1 rad control steps)
# Doubted edges (Explorer._doubt): a plan that fails in an activation casts doubt on the triplets of that
# activation; an edge doubted more often than plans over it succeeded is dropped and its (place,
# behavior) tried afresh, at most REDO_TRIES times each.  Most wrong edges were recorded from a wrong
# belief of where the robot stood (benchmarks/explore_beliefs.py, val 500000-500002: 34 of 59), and a
# plan over such an edge fails.  On 24 val buildings
# it changed precision 77.5 -> 76.6%, recall 60.1 -> 61.0%, activations 136 -> 147: off.
DOUBT_EDGES = False
REDO_TRIES = 1
# Door points without an office (Explorer._cut_doorless).  A hall's picture that passes at the side as
# the robot enters the hall makes a door point as an office door's picture does, but io from it ends in
# the hall, not in an office; the cf into it and the cf out of it are then both wrong edges (the one
# from the corridor should end at the hall mouth).  At the end, a door point that only cf led to and
# from, from which every io was tried and none entered an office, is cut out and its cf in and cf out
# joined (one an office was left to is a door).  It runs on the finished graph, so the robot's path is
# the same with it or without: on val 500000-500007 precision 70.8 -> 72.1%, recall 61.9 -> 62.4%
# (benchmarks/explore_buildings.py prints both, "before_cut").  Cutting door points that oo led to as
# well gave 72.8% / 62.2% there but took the way out of an office that exploration had found.
CUT_DOORLESS = True
# The executor's overshoot recovery (drove past a door to the corridor's end: turn round, cf back to the
# door's twin, the same doors the other way) also works on learned graphs (agent.executor.twin).  Off
# while exploring: there the explorer relocalises by itself.  On, the 20 eval buildings gave precision
# 87.3 -> 86.9%, recall 75.8 -> 74.8% (1000014 no longer stopped lost); off, exploring is as before.
OVERSHOOT = False
# Lost inside a hall (Explorer._leave_hall).  A robot lost after a failed ch stands anywhere in the hall,
# often in a corner, and the picture in view there is seldom the far picture of the mouth nearest it:
# val 500000-500005, relocalisations that ended in a hall were right 5 times of 26, nearly all
# started inside the hall (pd said hall within 3-4 steps).  pd says hall at every pose in a hall, so
# it cannot show the way out; the cf net, turning round where it stalls, drives out into a corridor
# from 55 of 60 random hall poses (median 140 control steps; python benchmarks/leave_hall.py).  A lost
# cf that meets a steady hall within INSIDE_HALL_STEPS steps leaves the hall that way instead, and
# relocalises in the corridor.
LEAVE_HALL = True
INSIDE_HALL_STEPS = 10
LEAVE_HALL_STEPS = 400
LEAVE_HALL_ON_M = 1.0               # on into the corridor once pd says corridor steadily
LEAVE_HALL_RUN = 8                  # steps in a row of pd corridor with progress: out of the hall
LEAVE_HALL_TRIES = 3                # per relocalisation (they do not count as its attempts)
# Two door points followed by one (GraphRecorder's ``merge_doors``).  The first explorer merged them,
# taking one for a picture written twice, but the point they are followed by is named by lmpd: a
# picture taken for another of like colours then merged two real door points, the merge moved their
# door pairs together, and two offices on one side became one (``_learn_start_office``), whose edges
# all went wrong (val 500002: O6's office merged into O2's, and 6 of the 14 plans ran over one wrong cf).
# Kept apart, the second cf predecessor is a conflict: one wrong edge, not a cascade.  On val
# 500000-500011 precision 73.6 -> 79.2%, recall 59.4 -> 71.3% (390 -> 469 right of 530 -> 592 learned
# edges; python benchmarks/explore_buildings.py --split val --first F --buildings 6 --offices 8, F = 0, 6).
MERGE_DOOR_POINTS = False
# Facing doors whose pictures hang on opposite sides of them (0.85 m before one door, past the other)
# pass out of view 1.7 m apart, so a cf makes two door points of them, joined by a cf that goes
# nowhere (val 500001: 8 of its 14 plans ran over one such edge, most of them before both doors were
# measured: python benchmarks/explore_beliefs.py --seed 500001 --plans).  Pictures cannot tell that from two
# doors 1.7 m apart; the doors' own positions can, and own odometry measures them: an io's forward
# travel until its commanded turn passes IO_TURN_DEG, plus IO_TURN_LEAD_M (the turn starts before the
# door; python benchmarks/io_door_offset.py), places the door from where the picture left the view.
# A cf between two such door points (one door each) whose doors odometry puts within MERGE_DISTANCE
# (the graph's own rule for one decision point) merges them (``_merge_facing``).  On one side that is a
# door whose picture was not recognised a cf later and was written again (val 500003): its two names
# then make one office.
MERGE_FACING = True
# The other way round: two doors close together on opposite walls (separate decision points in the
# graph, 0.75 m or more apart) whose pictures pass together (``_facing`` makes one point of them) or
# in the other order than the doors (two points, in picture order).  Each io's odometry places its
# door; a door point whose two doors, measured from the same stop, come out SPLIT_M or more
# apart becomes two points in door order (``GraphRecorder.split``), and two points joined by a cf
# whose doors come in the other order are swapped (``GraphRecorder.reorder``).  The cf between them
# is marked ``same_stop``: the robot stopped for the first stands before both doors, and the executor
# runs that cf as "already there" (``agent.executor.same_stop``).  The ground truth orders its door
# points by doors, so without this the pair's cf, io and oo edges went to the wrong points (eval:
# 32 of the 38 door-to-door cf edges whose pictures are under 1.5 m apart or inverted were missed).
SPLIT_FACING = True
# Split only when odometry puts the doors SPLIT_M or more apart, not at the graph's 0.75 m: door gaps
# come in steps of 0.5 m and the two doors' io odometry reads long (eval, the splits made at 0.75 m:
# doors 0.5 m apart measured 0.78, 0.82, 0.96 m; 1.0 m apart 0.93, 1.95, 2.00 m; 1.5 m 1.24-1.83 m).
SPLIT_M = 0.9
# A hall's side-wall picture that passes at the side before pd says hall makes a door point, and the
# cf into it ends there; io from it fails (the robot ends in the hall), and the hall mouth beyond is
# never reached by that cf (eval 1000017: H1n and the corridor behind it, 10 places, never found).
# Once that picture is known as a hall mouth's, such a door point (only cf in and out, every io from
# it failed) is dropped and its predecessor's cf tried again, which now ignores the picture at the
# side (``_drop_doorless``; ``_cut_doorless`` does the same on the finished graph, too late).
DROP_HALL_DOORS = True
# A picture on a hall's side wall (the far wall's of another mouth, seen through this one) leaves the
# view at the side while the robot is still in the corridor, and made a door point that no io could
# enter, cut out at the end with the one cf out of its corridor (CUT_DOORLESS): on eval 1000012 and
# 1000018 three offices each had no way out that a plan could use.  Office doors are >= 2.5 m from a
# hall's edge (offices start MARGIN, 5 m, from a lattice node), so past each picture that leaves at
# the side the cf peeks HALL_PEEK_M further on: pd saying hall in HALL_PEEK_NEED of the last
# HALL_PEEK_FRAMES views there makes it go on into the hall and end at its mouth; otherwise the robot
# undoes the peek's commands in reverse, back to where the door's io begins and facing as before
# (``Explorer._hall_ahead``; a straight back-up left it turned by what the cf net had steered, and eval
# 1000010's exploration parted from the one without peeks before any peek found a hall).  pd alone
# where the cf stopped was not enough: it said corridor there, 0.3 m before the hall.  Session 33, with
# SIDE_KEYS, eval (benchmarks/explore_buildings.py, 20 buildings): 1000012 94.2 -> 100% recall, 1000018
# 94.2 -> 100%; in 6 explorations run with a copy that printed the simulator's place at each peek
# that found a hall, 6 of 7 stood in one; the seventh (1000002, relocalising) stood at O3's door 3 m
# before the hall, pd seeing into it, and that door was passed.
HALL_SIDE_CHECK = True
HALL_PEEK_M = 1.0
HALL_PEEK_FRAMES, HALL_PEEK_NEED = 3, 2
# Two picture names on one side of a door point were taken for one office written twice, and their
# offices merged (``_learn_start_office``).  On the 26 explorations of session 29 (20 eval, 6 val) the
# 20 such pairs that were one picture had keys' mean cosine 0.85-0.96, the 5 that were two offices
# 0.11-0.45 (facing doors or doors close together misread): eval 1000005's O8 was merged into O7's
# second name and no mission could reach it; 1000004 (O3 and O2) and 1000006 (O8 and O7, O4 and O5)
# had such pairs too.  A pair whose keys agree less than MIN_COS (agent.picture_merge's) now stays two
# offices (SIDE_KEYS; eval 1000005 84.2 / 88.9 -> 94.7 / 100% with HALL_SIDE_CHECK).
SIDE_KEYS = True
# A door passed without its picture being seen: the cf from the door point before it ends at the
# point after it, and a later cf from the skipped door ends there too (eval 1000005, 1000007, 1000016:
# a hall mouth followed both a door and the door before it).  The ground truth has one cf predecessor
# per decision point, and both cf stop by the same rule at the same place, so the longer one (by own
# odometry) started before the other's start: it is made to end there instead (``_skipped_door``),
# when the two differ by SKIPPED_DOOR_M or more and the nearer start has no cf predecessor yet.
SKIPPED_DOOR = True
# A hall mouth's exits tell it from the hall's other mouths: in a T-shaped hall each of the three has
# its own pair.  A known hall picture at a cf's end is surveyed again (_survey_hall), and exits that
# differ from the known mouth's mean the picture was another mouth's, taken for that one (1000004's
# east mouth for its north one, 1000007's east for its south: designs of the same colours).
HALL_EXITS_CHECK = True
# A picture passed at the side whose passing views named no known place, but whose frontal views name
# a hall mouth's, is an office's taken for that hall picture (a hall's own side picture passing is
# named by its passing views and is not a door, see _open_cf): 1000005's O6, green on cyan like its
# hall's south picture, made a door point and an office named by the hall's picture, which missions
# to O6 could not find.  It is written as a new picture.
HALL_NAMED_DOOR_NEW = True
# A doorless point (every io from it failed, only cf in) from which no cf was recorded and none can be
# tried any more (the robot was lost after its io, and plans to it failed since) is a dead end that
# _cut_doorless would only delete, leaving its cf predecessor with no way on: 1000004's `EO3r cf H1w`,
# the one way out of a corridor, became a cf to a picture passed just before the hall mouth, and two
# of five missions could not be planned.  It is dropped as a hall picture's door point is, and its
# picture passed at the side is ignored from then on (``_drop_doorless``).
DROP_DEAD_ENDS = True
# An oo that turned the wrong way leaves the robot at its door's other direction, and the cf after it
# is recorded from the wrong point: on eval 1000004 the start office's oor went left once, and the
# cf from its right-hand point (a dead end in truth) was recorded to where its left-hand point's cf
# leads, a dead edge that two of five missions planned over.  The two directions of one door never
# lead by cf to one place, so such a cf records nothing (``_other_way_out``); the robot is where its
# end names it.
OTHER_WAY_OUT = True
# The robot's heading by its own commanded turns (a gyro's job; proprioception, not the pose) says
# which way it travels when a picture passes.  A door point is one direction of travel past a door,
# so a picture named as a known door's on the same side must pass while the robot heads the way it
# did there (on the other side: the opposite way), and a hall mouth is always reached heading the same
# way.  A name that breaks this by more than COMPASS_DEG is another picture taken for that one,
# written as new (``Explorer._compass_contradicts``).  The simulator turns the robot exactly as
# commanded, so here the heading does not drift; the rule only needs it within COMPASS_DEG.
COMPASS = True
COMPASS_DEG = 45.0
COMPASS_STEPS = 10                    # the heading of a sighting: the mean over the cf's last steps
# A cf that passes a picture within its first COMPASS_STEPS steps (the door right after a ch, or the
# next door after an oo) gave that sighting no heading, so the compass could not rule its name out:
# eval 1000007 took O7's picture for O6's (L7) 8 steps after a chr into the east corridor, heading
# 89 deg off O6's door, and joined O5's door point to O8's by cf both ways.  COMPASS_EARLY: from
# COMPASS_MIN_STEPS steps on, the mean of the steps so far is the heading, if they lie within
# COMPASS_SETTLED_DEG of each other (not still turning) (``sighting_heading``).  Off: it fixed that
# sighting, but it changes the path, and on the 20 eval buildings (session 35, with PICTURE_PAST at
# one threshold of 1.5 m) four explorations came out otherwise and the rest the same: precision /
# recall 95.19 / 96.21 -> 95.37 / 96.50%, missions 207 -> 206 of 240 (1000004 9 -> 7, 1000007
# 9 -> 4, 1000018 6 -> 12, 1000005 11 -> 11): no gain that is not chance.
COMPASS_EARLY = False
COMPASS_MIN_STEPS = 3
COMPASS_SETTLED_DEG = 10.0
# Out of one office straight into the one whose door faces it (oio): the ground truth has that edge for
# doors at the same place along the corridor, and 10 of the 74 edges exploration missed on eval were
# oio, never tried.  It is tried from an office whose door point holds a door on the other side too,
# both doors measured by io odometry from that point within OIO_GAP_M; one that ends in an office
# records the facing office.  Doors 0.5 m apart also share a decision point but have no oio, and that
# odometry cannot tell them apart (eval, facing pairs truly 0.0 m apart: 0.03, 1.07 m; 0.5 m apart:
# 0.03, 0.10, 0.18, 0.48, 0.68 m), nor can pictures; the oio itself can.  Integrating its own commands
# in the compass's frame (``TrackOdometer``), the robot's travel along the corridor over its crossing
# (the last run of frames that pd does not call office) is the doors' offset: pairs 0.0 m apart
# -0.11..0.04 m, 0.5 m apart 0.24..0.46 m (eval 1000003, 1000013, 1000014).  An oio that travelled
# OIO_ALONG_M or more along the corridor records nothing.
OIO = True
OIO_GAP_M = 0.3
OIO_ALONG_M = 0.2
SKIPPED_DOOR_M = 1.5
# The cf after an oo is measured from where it began, backed up to about its door, not from where the
# oo settled 1.5 m on: a cf from a stop at a door point begins within ~1.5 m of its door too, so the
# two compare.  Measured from the oo's end (before session 28), a cf after an oo read up to 1.85 m
# shorter than one from a stop at the same door: two of the three doors SKIPPED_DOOR put in on eval
# came from such a cf that read 0.0 m (1000006, 1000008: an office's picture written twice, its two
# door points then joined as if a door between had been skipped).
# After an oo the robot stands about 1.4 m past its door (executor.CF_START_AHEAD_M), past pictures
# that hang up to ~1.3 m ahead at the side, which a cf from there never sees pass: with the floor
# plans' picture placement, the first cf after most oo then skips the next door (of 240 oo on the
# 20 eval + 6 val plans whose next place is a door, 140 skip it: benchmarks/oo_dead_zone.py; 13 of 16
# skip-one cf edges in 8 eval graphs started at an oo's door point).  Backing this far along the
# corridor before that cf puts those pictures in view (50 skip), while the picture of a door that
# shares the start's stop stays out of it (none; 5 at 2.0 m).
BACK_AFTER_OO_M = 1.5
# The finished graph is completed from each corridor's one order of doors (agent.corridor_order): a
# cf that skipped doors the other direction has between its ends is re-routed through them, a cf the
# other direction implies where this one has none is added, and (INFER_UNTRIED_IO) an io never tried
# at a door point whose side shows one known office's picture is added.  On session 29's 20 eval
# explorations (the same paths: it runs after them): precision 92.40 -> 92.86 -> 92.87 -> 93.00%,
# recall 91.86 -> 92.23 -> 92.42 -> 93.28% for those three steps (val 500000-500005: 87.70 -> 87.70
# -> 87.42 -> 87.58%, 81.37 -> 81.37 -> 81.37 -> 82.30%: one wrong cf read off the other direction);
# every edge added is marked ``inferred``.
CORRIDOR_ORDER = True
INFER_UNTRIED_IO = True
# The same for a door point whose io was tried and failed, or never run because the plans to get
# there failed (eval 1000009: O7's door point was reached only from the hall by chr, and io needs a
# cf before it): the picture passed on that side, so the door is there (INFER_KNOWN_IO).
INFER_KNOWN_IO = True
# A door point that no cf enters and that no plan can reach from the start (the robot got there only
# by relocalising) gets the cf the other direction implies, even where the point it starts from has a
# cf out already (``fill_reverse`` needs it to have none): eval 1000007's O7 and 1000011's O2, whose door
# points had io, oo and a cf out, were offices no mission could be planned to (``reach_islands``).
# On session 35's 20 pickled eval explorations (a one-off script; it changes no path) it added 3
# edges, 2 right, the third between the two halves of one decision point (1000016, facing doors):
# precision / recall 95.19 / 96.21 -> 95.12 / 96.40%.
REACH_ISLANDS = True
# Last, a picture written under two names (lmpd missed it passing, so it was written anew) is made
# one place again: offices, hall mouths and door points of the two names merge, and the memory keeps
# one name (agent.picture_merge, by the mean cosine of the two names' agreeing keys, which are taken
# facing the picture both times).  It runs on the finished graph, so the path is the same either way.  Eval (the
# README's status commands): 93.04 / 93.56% -> 93.37 / 93.56% (17 merges, all of one picture; missions
# 196 of 240 both ways); val 500000-500005 92.95 / 87.58% -> 93.51 / 87.58% (4 merges, all right).
# One-off measurements on session 29's pickled eval explorations (scripts not kept): a cf from a door
# point to its own copy made 17 of the 78 wrong edges; merging names that share a door point too
# joined corridors (1000016 recall 90.7 -> 77.8%; all 20: 94.27 / 91.10%); the same 240 missions on
# the unmerged graphs and memories: 196 as well, unplannable 18 -> 16 (1000007, 1000018).
PICTURE_MERGE = True
# An office node with no edge left at the end (a second name of its picture that nothing entered,
# kept apart from the office whose io was recorded there, or one a merge emptied) is no place a
# plan can reach or leave; it is dropped (the memory keeps the picture).  Eval 1000005: O7 had a
# well-joined office and an edgeless one named L12, so missions to O7 were unplannable
# (DROP_EDGELESS_OFFICES).
DROP_EDGELESS_OFFICES = True
# Names that are one picture by their keys (MIN_COS) but that the merge above leaves alone because one
# shares a door point with another picture stay two places; the finished graph lists them as
# ``same_picture`` pairs, and a plan to either accepts a sighting of the other (agent.executor.marks).
# Eval 1000002: O8 written as L10 and L14 (keys' cosine 0.895), a plan's cf to L10's door point
# drove on past it to the dead end while lmpd named the picture L14 (SAME_PICTURE).  Two names on one
# side of the two door points of a ``same_stop`` cf are paired from a cosine of 0.5, and a plan to
# the office of either may end at the other's (``agent.planner.same_place``): eval 1000002's O6 (L9
# and L13, 0.75) and 1000004's O3 and O4 were offices under two names whose missions drove to the
# second after entering the first; session 35's explorations offline, missions 207 -> 213 of 240.
SAME_PICTURE = True
# An office never entered (its io failed from both directions: eval 1000018's O4, whose door is 0.5 m
# from O5's on the other wall) has no node, although its picture passed on one side of one door point
# and on the other side of another, so no mission to it could be planned.  At the very end such a
# picture gets its office, with io in and oo out at both points (``infer_offices``; names that a
# ``same_picture`` pair gives another office are left alone).  On session 35's 20 pickled eval
# explorations it added one office, O4 of 1000018, with its 4 edges, all right (recall 90.4 -> 98.1%
# there), and nothing elsewhere.
INFER_OFFICES = True
# Where an office's picture hangs: a run to a door whose picture hangs before it (0.85 m, in that
# direction) must go on further after the picture leaves the view than one whose picture hangs past
# it (the executor's CF_BEFORE_DOOR_M / CF_PAST_DOOR_M; a guided tour says which).  Without it, a
# mission on a learned graph stopped halfway and the io started about 2 m before the door or further,
# where it times out (eval 1000007: both south-going plans to O1, whose picture hangs before its door
# beyond O2's).  The explorer measures it: an io after a cf finds its door ``door_m`` past where the
# picture left the view (about LOOK_AHEAD_M ahead then).  The picture hangs past its door when
# ``door_m`` is below PICTURE_PAST_M[0], before it when above PICTURE_PAST_M[1]; in between it is not
# known (the executor's default run-on).  Measured on session 35's 20 eval explorations (308 doors
# measured from their own door point): pictures past their doors 0.73-2.20 m (15 of 158 over 1.4),
# before them 1.02-3.39 m (15 of 150 under 2.3, one under 1.4); one threshold (1.5 m) was wrong for
# 16.  The door point of the other direction gets the opposite.
# Written into the finished graph as each door point's ``picture_past`` (picture -> bool), read by the
# executor; the path does not depend on it.
PICTURE_PAST = True
PICTURE_PAST_M = (1.4, 2.3)
# PICTURE_PAST_LIVE (off: not measured yet): the same written before each leg that exploration runs on
# the executor, so its own runs to known doors stop where an io can start (this changes the path).
PICTURE_PAST_LIVE = False
# A facing picture (one view at the frame's other edge, then the look) that nothing names, at a door
# point whose passing picture is known and that holds one picture on that side already, is that
# picture: written anew it names the same office (two names on one side of a point are merged).  In
# session 29's eval 1000006 O8's picture was written 14 times, 13 of them as the facing picture of one
# door point where the robot relocalised again and again; door points ended with 7 and 4 names on one
# side in 1000007, 3 in 1000016 and 1000018.  Eval (the README's status commands): 93.00 / 93.28% ->
# 93.04 / 93.56% (1037 -> 1043 right, 985 -> 988 found, places never found 10 -> 8; only 1000006,
# 1000007 and 1000018 changed), missions 25 / 28 of 30 both times; val 500000-500005 87.6 / 82.3% ->
# 93.0 / 87.6% (500003 and 500004 changed).
FACING_KNOWN = True
# A cf's start's own pictures (``ignore`` of _open_cf) pass, if at all, within its first metre; one
# named so that passes this far on is another picture taken for it, written as new (eval 1000014,
# where O2's door points were never found before: recall 71 -> 90%; O2's picture is blue on black,
# that of its neighbour on the wall, the start office O1, black on blue).
MARK_PASS_M = 2.5
# A picture about to be written anew whose keys (the views it would be written from) agree with one
# picture's keys already written (mean cosine over slot pairs, KEYS_SAME_COS or more) is that picture
# seen again: lmpd's per-view score missed it, but keys made from the same views of one picture agree
# far more than those of two pictures do (session 30, a one-off script over the memories that session
# 29's code wrote on the 20 eval buildings: of 70 pairs of names written for one place, 56 at 0.8 or
# more; of 1586 pairs of different places one, 0.86, where a pair of the same place scored 0.88).
# The best such picture is taken; its keys get the new views as more slots.  Not for a sighting taken
# for a picture it cannot be (``fresh``), nor for a name the compass or a hall rules out.  Off: it
# changes the path, and the buildings it changed went both ways.  Eval (the README's status
# commands): 93.04 / 93.56% -> 93.98 / 93.75% (1043 -> 1014 right of 1121 -> 1079 learned edges,
# 988 -> 990 found; 150 -> 136 activations; 1000011 90.8 / 98.0 -> 98.1 / 100, 1000008 84.1 / 90.4 ->
# 90.6 / 92.3, 1000012 100 / 94.2 -> 100 / 100, but 1000016 85.9 / 90.7 -> 90.0 / 81.5, 1000004 87.0 /
# 88.5 -> 83.9 / 86.5), missions 25 -> 24 of 30 (2 unplannable: an office never found); val
# (``--split val --first F --buildings 2 --offices 8``, F = 0, 2, 4) 92.95 / 87.58% -> 91.64 / 82.92%
# (290 -> 274 right of 312 -> 299, 282 -> 267 found; 500004 91.4 / 94.4 -> 87.0 / 74.1, 500003
# 98.2 / 100 -> 94.3 / 92.6).  The namings themselves were right: ``behavenav explore --seed S
# --offices 8 --json s.json`` with it on, ``same_keys`` in the JSON, 3 of 3 for S = 500004 and 2 of 2
# for 1000004 (``--max-activations 50``, 1000016: 1 of 1).  What goes worse is what follows: a right
# name joins the new place to whatever the graph already holds under it, errors included.  In 500004
# (the same command with it off and on) the first chs into C3 (activation 10) ended at O2's door
# point, which so took O7's new picture L4; at the second (93) that picture, named L4 by its keys,
# took C3's first door to O2's point again (C3r cf EO2r, O8's io and oo there), and C3's doors were
# never found (recall 94.4 -> 74.1%).  Written anew as L12 (off), it began a copy of its own, right.
SAME_KEYS = False
KEYS_SAME_COS = 0.8
# A picture the passing views' votes name is taken only if the sighting's own keys (pooled around the
# tracked picture, as a written key is) agree with that picture's: mean cosine >= KEYS_KNOWN_COS;
# else it is looked at face on, as an unnamed one is.  A vote scores the whole frame, so the other
# picture of a facing pair can win it.  Session 31 (a one-off script logging every recognition of
# session 29's code, the truth from the scorer's segmentation): on the 20 eval explorations 40 of 672
# passing recognitions named the wrong picture; 26 of them had a cosine under 0.65 (9 of the 26 were
# taken, the rest ruled out by other checks), against 4 of the 632 right ones (2 of them at a hall,
# which the check leaves alone).  Val (6 buildings): 6 of 19 wrong (all taken) and 3 of 181 right
# (2 at a hall) under 0.65; the other 13 wrong ones are look-alike pictures (cosine 0.70-0.91:
# 500001's and 500002's start office taken for another office).  On, with the status commands: eval
# 93.04 / 93.56% -> 93.26 / 94.98%, missions 25 of 30 as before; val 92.95 / 87.58% -> 89.12 /
# 86.34% (500004 91.4 / 94.4 -> 77.0 / 85.2: its first error, activation 10, is caught at 0.645, but
# the frontal look that follows names the same wrong picture and the path changes from there).  With
# SAME_KEYS on too: eval 94.96 / 94.41%, val 91.06 / 83.23%.  Not letting the frontal look name the
# picture the keys rejected (a variant run from a copy, not kept): eval 93.03 / 95.08%, val 87.43 /
# 89.44% (500002 88.9 / 74.1 -> 94.6 / 98.2, 500004 -> 70.4 / 79.6).  Off: see the README ("Tried in
# session 31").
KEYS_CHECK = False
KEYS_KNOWN_COS = 0.65
# A ch or cc whose cf then found nothing (lost, a dead end) is not recorded: its corridor start would
# be a place with nothing after it, and most such were no corridor at all (session 28's code on the
# 20 eval and 6 val buildings: 12 dangling starts after a ch, 9 of them wrong, 8 where the ground
# truth has no such exit, e.g. a hall mouth whose survey saw a corridor straight across).  The ch is
# tried again instead.  Off: with SAME_KEYS on (session 30), eval 93.98 / 93.75% -> 94.04 / 93.28%
# (chs 89 / 95 -> 98 / 92%; 1000001 98.2 / 100 -> 100 / 100, 1000008 90.6 / 92.3 -> 92.3 / 92.3,
# 1000005 87.0 / 87.0 -> 88.9 / 88.9, but 1000006 76.8 / 75.9 -> 69.8 / 64.8), missions 24 of 30 both.
CH_NEEDS_CF = False
IO_TURN_DEG = 45.0
IO_NEAR_M = 0.4                     # forward travel below this: the door was beside the robot ...
IO_TURN_LEAD_M = (0.13, 0.43)       # ... and the door this much further on (below IO_NEAR_M, above it;
                                    # means of 18 and 24 io in val 500001 and 500004, the latter 0.38-0.50)


# ------------------------------------------------------------------------------------------ perception
@dataclass
class Look:
    """One frame as the explorer sees it."""
    place_type: str
    region: int | None              # region of the most picture-like image region (None: no picture)
    column: int | None
    prob: float
    size: int                       # regions over OBJ_MIN
    second: list[int]               # other picture regions (for facing doors)
    place: str | None               # what the memory says the picture at ``region`` is
    rgb: np.ndarray
    centre: int | None = None       # the region nearest the middle of that picture (memory keys go there)


class Eyes:
    """pd + the lmpd net on one frame: the most picture-like region and what the memory calls it."""

    def __init__(self, pd: PlaceDetector, memory: LandmarkMemory) -> None:
        self.pd, self.memory = pd, memory
        self.net = memory.detector.net
        self.rows, self.cols = (int(v) for v in self.net.grid)

    def look(self, obs: Observation) -> Look:
        import torch
        place_type = self.pd.predict(obs.gray)
        desc, obj = self.memory.detector._regions(obs.rgb)
        prob = torch.sigmoid(obj[0]).numpy()
        return self._picture(place_type, desc, obj, prob, obs.rgb)

    def central(self, obs: Observation, within: float) -> Look:
        """The frame's picture nearest straight ahead, if its columns' centre lies within ``within``
        columns of the image's middle (other pictures left out, as if not there)."""
        import torch
        desc, obj = self.memory.detector._regions(obs.rgb)
        prob = torch.sigmoid(obj[0]).numpy()
        runs, centres = picture_runs(prob, self.rows, self.cols)
        mid = (self.cols - 1) / 2
        best = min(range(len(centres)), default=None, key=lambda i: abs(centres[i] - mid))
        if best is None or abs(centres[best] - mid) > within:
            return Look("hall", None, None, 0.0, 0, [], None, obs.rgb)
        keep = [k for k in range(prob.size) if runs[k % self.cols] == best + 1]
        return self._picture("hall", desc[:, keep], obj[:, keep], prob[keep], obs.rgb, keep)

    def _picture(self, place_type, desc, obj, prob, rgb, index: list[int] | None = None) -> Look:
        """The Look of the most picture-like region among these (``index``: their grid regions)."""
        r = int(prob.argmax())
        if prob[r] < OBJ_MIN:
            return Look(place_type, None, None, float(prob[r]), 0, [], None, rgb)
        prob_r = float(prob[r])
        if index is not None:                 # a subset: back to the whole grid, the rest not there
            r = index[r]
            full = np.zeros(self.rows * self.cols, prob.dtype)
            full[index] = prob
            prob = full
        on = np.nonzero(prob >= OBJ_MIN)[0]
        others = [int(k) for k in on if abs(int(k) % self.cols - r % self.cols) > 2]
        mine = [int(k) for k in on if abs(int(k) % self.cols - r % self.cols) <= 2]
        w = prob[mine]
        cy = float((np.array(mine) // self.cols * w).sum() / w.sum())
        cx = float((np.array(mine) % self.cols * w).sum() / w.sum())
        centre = min(mine, key=lambda k: (k // self.cols - cy) ** 2 + (k % self.cols - cx) ** 2)
        return Look(place_type, r, r % self.cols, prob_r, int(len(on)), others,
                    self.identify(desc, obj), rgb, centre)

    def identify(self, desc, obj) -> str | None:
        """The memory place the image shows (the paper's hard max over the summed region scores, as
        :meth:`LandmarkMemory.detect`; the regions' objectness weights them), or None."""
        import torch
        mem = self.memory
        if not mem.slots:
            return None
        with torch.inference_mode():
            q = self.net.queries(desc, obj)
            alpha = self.net.scores(q, torch.from_numpy(mem._keys), torch.from_numpy(mem._slot_place),
                                    len(mem.places))[0]
        best = int(alpha.argmax())
        return mem.places[best] if float(alpha[best]) > mem.detector.unknown_score else None


def picture_runs(prob: np.ndarray, rows: int, cols: int) -> tuple[np.ndarray, list[float]]:
    """The pictures in view as runs of region-grid columns with a region over OBJ_MIN: each column's
    run label (0: none; run ``i`` is label ``i + 1``) and each run's centre column, weighted by its
    regions per column."""
    from scipy import ndimage
    on = (prob >= OBJ_MIN).reshape(rows, cols).sum(0)
    runs, n = ndimage.label(on)
    return runs, [float(c) for (c,) in ndimage.center_of_mass(on, runs, range(1, n + 1))]


def region_box(region: int, rows: int, cols: int, h: int = 120, w: int = 160) -> tuple[int, int, int, int]:
    """Pixel box (x0, y0, x1, y1) of a region of the lmpd grid (to write the memory at that region)."""
    r, c = divmod(region, cols)
    return (c * w // cols, r * h // rows, (c + 1) * w // cols, (r + 1) * h // rows)


@dataclass
class Sighting:
    """A picture the robot passed or stands before: its side of travel, views and what memory said."""
    side: str                                   # left / right / ahead / hall
    views: list[tuple[np.ndarray, int]] = field(default_factory=list)    # (rgb, region)
    votes: Counter = field(default_factory=Counter)
    steps: list[int] = field(default_factory=list)                       # the robot's step count at each view
    sizes: list[int] = field(default_factory=list)                       # picture regions in each view
    fresh: bool = False                         # taken for a picture it cannot be: written as new
    heading: float | None = None                # own heading (rad) as it passed (COMPASS; None: unsettled)


class Tracker:
    """Follows the most picture-like region from frame to frame and says when it passes out at a side."""

    def __init__(self, cols: int) -> None:
        self.cols = cols
        self.track: Sighting | None = None
        self.last_col: int | None = None
        self.gone = 0

    def update(self, look: Look, step: int) -> Sighting | None:
        if look.column is None:
            self.gone += 1
            if self.gone >= 2:
                self.track, self.last_col = None, None
            return None
        self.gone = 0
        if self.track is None or self.last_col is None or abs(look.column - self.last_col) > 2:
            self.track = Sighting("?")
        self.last_col = look.column
        t = self.track
        t.views.append((look.rgb, look.centre))
        t.steps.append(step)
        t.sizes.append(look.size)
        t.votes[look.place] += 1
        if len(t.views) >= TRACK_MIN_FRAMES:
            if look.column < EDGE_COLUMNS or look.column >= self.cols - EDGE_COLUMNS:
                t.side = "left" if look.column < EDGE_COLUMNS else "right"
                self.track, self.last_col = None, None
                return t
            lo, hi = AHEAD_COLUMNS
            grew = len(t.sizes) >= AHEAD_FRAMES and min(t.sizes) <= AHEAD_REGIONS // 2
            if look.size >= AHEAD_REGIONS and lo <= look.column <= hi and grew:
                t.side = "ahead"
                self.track, self.last_col = None, None
                return t
        return None


@dataclass
class CfEnd:
    """How an open-ended cf ended: at "door" (sightings of the pictures there), "hall", "ahead" (a
    junction's picture on the wall ahead), or "dead end" / "timeout" (nothing recognisable)."""
    kind: str
    sightings: list[Sighting]
    steps: int
    metres: float = 0.0             # own odometry until it ended (a door: until the picture left the view)


def _majority(votes: Counter) -> str | None:
    known = [(n, c) for n, c in votes.items() if n is not None]
    return max(known, key=lambda nc: nc[1])[0] if known else None


def _recognised(votes: Counter, need: int = NAME_VOTES) -> str | None:
    """The known picture that the votes name: at least ``need`` votes, more than "unknown" got.  One vote
    is not enough: a picture not yet in the memory gets a known name in about a quarter of its views,
    and a single such vote (a facing door seen in one frame, a hall reached in one) put the robot at the
    wrong place and corrupted the graph from there on."""
    best = _majority(votes)
    return best if best is not None and votes[best] >= need and votes[best] > votes[None] else None


# ------------------------------------------------------------------------------------------ events
@dataclass
class ExploreEvent:
    """One report of a running exploration: "activation" (a tried behavior and what it recorded),
    "wrote" (a new picture ``place`` written from views taken at the robot's steps ``frames``),
    "navigate" (a plan run with the executor), "lost" / "relocalised", "left hall" (lost inside a hall,
    ``_leave_hall``; ``ok``: out in a corridor), "surveyed" (a new hall mouth's
    exits, ``detail``), "start picture" (``place``: where looking for the start office's picture
    ended; ``ok``: it was found), "dropped" (``triplet``: an edge a plan failed over, to be tried
    again), "cut" (``place``: a door point without an office, cut out at the end), "merged"
    (``triplet``: two door points found to be one, ``_merge_facing``), "skipped door" (``triplet``: the cf
    that now ends at a door point its run passed unseen, ``place``: where it ended before), "misnamed
    hall" (``place``: a new hall mouth whose picture was taken for a known mouth's of other exits),
    "hall side" (``place``: what the votes named a picture passed at the side, ``detail``: its side,
    when pd said hall just past it, HALL_SIDE_CHECK), "dropped door" / "dropped dead end" (``place``: a
    doorless point dropped, ``detail``: the point whose cf is tried again), "compass" (``place``: a
    known picture that a sighting passed heading otherwise than it did before, COMPASS), "same keys"
    (``place``: the written picture a picture about to be written anew was found to be by its keys,
    SAME_KEYS; ``frames`` as for "wrote"), "keys disagree" (``place``: a picture the votes named that
    the sighting's keys do not match, KEYS_CHECK), "kept apart" (``place``: a door point holding two
    names on one side whose keys say two pictures, SIDE_KEYS; ``detail``: which), "picture merged"
    (``place``: a name dropped at the end as another's picture written again, PICTURE_MERGE;
    ``detail``: the name kept and the keys' cosine), "dropped office" (``place``: an office node left
    without edges, DROP_EDGELESS_OFFICES), "same picture" (``place`` and ``detail``: two names of one
    picture that both stay, SAME_PICTURE)."""
    kind: str
    index: int
    behavior: str = ""
    triplet: tuple[str, str, str] | None = None
    steps: int = 0
    ok: bool | None = None
    place: str | None = None
    frames: list[int] = field(default_factory=list)
    regions: list[int] = field(default_factory=list)    # the image region of each written view
    detail: str = ""


@dataclass
class ExploreResult:
    graph: nx.DiGraph
    memory: LandmarkMemory
    activations: int
    steps: int
    untried: list[str]              # "place behavior" pairs left when the budget ran out
    failed: list[str]               # pairs tried TRIES times without a recorded result
    conflicts: list[str]
    stopped_by: str                 # "done", "activation budget", "step budget", "lost", "stopped"
    cut: list[str] = field(default_factory=list)    # door points without an office, cut out (CUT_DOORLESS)
    uncut: nx.DiGraph | None = None                 # the graph before that cut (benchmarks score both)
    merged: list[tuple[str, str]] = field(default_factory=list)   # (kept, dropped) door points (MERGE_FACING)
    split: list[tuple[str, str]] = field(default_factory=list)    # (first, second) door points (SPLIT_FACING)
    skipped: list[tuple[str, str]] = field(default_factory=list)  # cf made to end at a skipped door (SKIPPED_DOOR)
    completed: list[str] = field(default_factory=list)   # what the corridor order changed (CORRIDOR_ORDER)
    uncompleted: nx.DiGraph | None = None                # the graph before that (benchmarks score both)
    pictures_merged: list[tuple[str, str, float]] = field(default_factory=list)  # (kept, dropped, cosine)
    unmerged: nx.DiGraph | None = None                   # the graph before PICTURE_MERGE (and INFER_OFFICES)


class Gyro:
    """The explorer's body with its heading integrated from its own commanded turns (see COMPASS)."""

    def __init__(self, body: Body) -> None:
        self.body = body
        self.heading = 0.0

    def observe(self) -> Observation:
        return self.body.observe()

    def act(self, vx: float, vy: float, omega: float):
        self.heading += omega * CONTROL_DT
        return self.body.act(vx, vy, omega)

    def __getattr__(self, name: str):
        return getattr(self.body, name)


def sighting_heading(recent: Sequence[float]) -> float | None:
    """The heading (rad) a picture passed at, from the gyro's headings over a cf's last steps (at most
    COMPASS_STEPS of them): their mean once there are COMPASS_STEPS; with COMPASS_EARLY, from
    COMPASS_MIN_STEPS on if they lie within COMPASS_SETTLED_DEG; else None (unsettled)."""
    n = len(recent)
    if n >= COMPASS_STEPS:
        return sum(recent) / n
    if COMPASS_EARLY and n >= COMPASS_MIN_STEPS and \
            max(recent) - min(recent) <= math.radians(COMPASS_SETTLED_DEG):
        return sum(recent) / n
    return None


def picture_past(door_m: float) -> bool | None:
    """Whether an office picture hangs past its door, from ``door_m``, the metres from where it left
    the view to its door (see PICTURE_PAST): True, False, or None where that cannot tell."""
    if door_m < PICTURE_PAST_M[0]:
        return True
    if door_m > PICTURE_PAST_M[1]:
        return False
    return None


def angle_between(a: float, b: float) -> float:
    """The absolute difference of two headings, in degrees (0-180)."""
    return abs(math.degrees(math.atan2(math.sin(a - b), math.cos(a - b))))


class TurnOdometer:
    """The explorer's body during one io: integrates its own commanded velocities until the commanded
    turn passes IO_TURN_DEG, which says how far ahead the door was (proprioception, not the pose)."""

    def __init__(self, body: Body) -> None:
        self.body = body
        self.yaw = self.forward = 0.0
        self.turned = False

    def observe(self) -> Observation:
        return self.body.observe()

    def act(self, vx: float, vy: float, omega: float):
        if not self.turned:
            self.forward += (vx * math.cos(self.yaw) - vy * math.sin(self.yaw)) * CONTROL_DT
            self.yaw += omega * CONTROL_DT
            self.turned = abs(self.yaw) > math.radians(IO_TURN_DEG)
        return self.body.act(vx, vy, omega)

    def door_ahead(self) -> float | None:
        """Metres from where the io started to the door along the heading (None: it never turned)."""
        if not self.turned:
            return None
        return self.forward + IO_TURN_LEAD_M[0 if self.forward < IO_NEAR_M else 1]


class TrackOdometer:
    """The explorer's body during one oio: integrates its own commanded motion in the compass's frame
    and keeps each frame's place type, so that where it crossed the corridor can be read afterwards."""

    def __init__(self, gyro: Gyro, pd: PlaceDetector) -> None:
        self.gyro, self.pd = gyro, pd
        self.x = self.y = 0.0
        self.track: list[tuple[float, float, str]] = []     # (x, y, place type) at each frame

    def observe(self) -> Observation:
        obs = self.gyro.observe()
        self.track.append((self.x, self.y, self.pd.predict(obs.gray)))
        return obs

    def act(self, vx: float, vy: float, omega: float):
        h = self.gyro.heading
        self.x += (vx * math.cos(h) - vy * math.sin(h)) * CONTROL_DT
        self.y += (vx * math.sin(h) + vy * math.cos(h)) * CONTROL_DT
        return self.gyro.act(vx, vy, omega)

    def __getattr__(self, name: str):
        return getattr(self.gyro, name)

    def along(self, heading: float) -> float | None:
        """Metres travelled along ``heading`` over the crossing: the last run of frames that pd does
        not call office (before that, glimpses of the corridor through the door; pd may call the
        corridor a hall), from its first frame to its last.  None: no such run."""
        out = {k for k, (_, _, t) in enumerate(self.track) if t != "office"}
        if not out:
            return None
        last = first = max(out)
        while first - 1 in out:
            first -= 1
        (x0, y0, _), (x1, y1, _) = self.track[first], self.track[last]
        return (x1 - x0) * math.cos(heading) + (y1 - y0) * math.sin(heading)


# ------------------------------------------------------------------------------------------ explorer
class Explorer:
    """``Explorer(body).run()``: explore from the office the body stands in."""

    def __init__(self, body: Body, *, memory: LandmarkMemory | None = None, pd: PlaceDetector | None = None,
                 weights=None, max_activations: int = 400, max_steps: int = 40000,
                 on_event: Callable[[ExploreEvent], None] | None = None,
                 should_stop: Callable[[], bool] | None = None) -> None:
        self.body = self.gyro = Gyro(body)
        self.memory = memory if memory is not None else LandmarkMemory()
        self.pd = pd if pd is not None else PlaceDetector()
        self.eyes = Eyes(self.pd, self.memory)
        self.weights = weights
        self.max_activations, self.max_steps = max_activations, max_steps
        self.on_event = on_event or (lambda e: None)
        self.should_stop = should_stop or (lambda: False)
        self.rec = GraphRecorder(unnamed_keys=frozenset({START}), merge_doors=MERGE_DOOR_POINTS)
        self.steps = 0
        self.activations = 0
        self.tries: Counter = Counter()
        self.impossible: set[tuple[str, str]] = set()
        self._names = 0
        self.rng = np.random.default_rng(WANDER_SEED)
        self.driven_on = 0.0                # metres the last door's cf went on past the picture (_cf_on)
        self._start_met = not MEET_START    # the start office's picture looked for (_meet_start_picture)
        self.moved_by: str | None = None    # the behavior that really brought the robot where _try says
        self.confirmed: Counter = Counter()  # (u, behavior, v) -> plans that ran over it and succeeded
        self.doubts: Counter = Counter()     # ... -> plans that failed in the activation that ran it
        self.redone: Counter = Counter()     # (place, behavior) -> times its edge was dropped (_doubt)
        self.io_failed: Counter = Counter()  # (place, io) -> activations of it that entered no office
        self.came_by: str | None = None      # the behavior that brought the robot where it stands now
        self.door_m: dict[tuple[str, str], float] = {}   # (office key, side) -> metres from where its
                                             # picture left the view to its door, by odometry (io)
        self.cf_runs: list[tuple[tuple[str, str], float, tuple[str, str]]] = []  # door -> metres -> door
                                             # of open cf runs started where the cf before stopped
        self.merged: list[tuple[str, str]] = []  # door points merged by _merge_facing (kept, dropped)
        self.door_at: dict[tuple[str, str], str] = {}   # (office key, side) -> the point door_m was measured at
        self.split: list[tuple[str, str]] = []   # door points put in door order (first, second; SPLIT_FACING)
        self.cf_m: list[tuple[str, str, float]] = []   # open cf recorded: from, to, metres driven
        self.inserted: list[tuple[str, str, str]] = []  # (far start, skipped door point, end): _skipped_door
        self.not_doors: set[str] = set()     # pictures of dropped dead-end points (_drop_doorless)
        self.headings: dict[tuple[str, str], float] = {}  # (picture, side) -> heading it passed at
        self.kept_apart: set[tuple[str, str]] = set()  # two pictures on one side of a point (SIDE_KEYS)

    # ---------------------------------------------------------------- budget
    def _spent(self) -> str | None:
        if self.should_stop():
            return "stopped"
        if self.activations >= self.max_activations:
            return "activation budget"
        if self.steps >= self.max_steps:
            return "step budget"
        return None

    # ---------------------------------------------------------------- motion
    def _behavior(self, name: str):
        """A fresh run of behavior ``name`` (nets are cached by agent.behaviors; the object is cheap)."""
        from agent.behaviors import load_behavior
        return load_behavior(name, self.weights)

    def _turn_round(self) -> None:
        """The scripted turn on the spot by half a circle (own commanded rotation only)."""
        self._rotate(math.pi)

    def _rotate(self, angle: float) -> float:
        """The scripted turn on the spot by ``angle`` rad, to whole control steps; returns the commanded angle."""
        n = int(round(abs(angle) / (TURN_OMEGA * CONTROL_DT)))
        for _ in range(n):
            self.body.act(0.0, 0.0, math.copysign(TURN_OMEGA, angle))
            self.steps += 1
        return math.copysign(n * TURN_OMEGA * CONTROL_DT, angle)

    def _straight(self, metres: float) -> None:
        for _ in range(int(round(abs(metres) / (LOOK_SPEED * CONTROL_DT)))):
            self.body.act(math.copysign(LOOK_SPEED, metres), 0.0, 0.0)
            self.steps += 1

    def _look_at(self, side: str) -> tuple[list[tuple[np.ndarray, int]], list[int], Counter]:
        """Frontal views of a picture just passed on ``side``: the scripted look (on until abeam of it,
        face the wall, back off a little, three views, and the same moves undone to where it stood)."""
        turn = math.pi / 2 if side == "left" else -math.pi / 2
        ahead = LOOK_AHEAD_M - self.driven_on      # the cf has gone on past where the picture left the view
        self._straight(ahead)
        self._rotate(turn)
        self._straight(-LOOK_BACK_M)
        self._rotate(LOOK_ANGLES[0])
        views, steps, votes = [], [], Counter()
        for k, a in enumerate(LOOK_ANGLES):
            if k:
                self._rotate(a - LOOK_ANGLES[k - 1])
            look = self.eyes.look(self.body.observe())
            if look.region is not None:
                views.append((look.rgb, look.centre))
                steps.append(self.steps)
                votes[look.place] += 1
        self._rotate(-LOOK_ANGLES[-1])
        self._straight(LOOK_BACK_M)
        self._rotate(-turn)
        self._straight(-ahead)
        return views, steps, votes

    def _open_cf(self, ignore: set[str] = frozenset(), lost: bool = False) -> CfEnd:
        """Follow the corridor until the next decision point, whatever it is (module docstring);
        pictures in ``ignore`` (those of the place it starts at) do not count.  ``lost``: a hall
        with no far picture (FAR_PICTURE) is named by its most picture-like region, as a guess
        beats being lost (four ends without a name are)."""
        beh = self._behavior("cf")
        self.driven_on = 0.0
        tracker = Tracker(self.eyes.cols)
        types: deque[str] = deque(maxlen=PD_WINDOW)
        still, prev = 0, None
        halls = self._hall_pictures() | self.not_doors
        metres = 0.0
        recent: deque[float] = deque(maxlen=COMPASS_STEPS)
        for k in range(CF_LIMIT):
            heading = sighting_heading(recent)
            obs = self.body.observe()
            look = self.eyes.look(obs)
            types.append(look.place_type)
            if sum(t == "hall" for t in types) >= PD_NEED:
                s = self._far_picture(tracker) if FAR_PICTURE else self._hall_sighting(look, tracker)
                if lost and not s.views:
                    s = self._hall_sighting(look, tracker)
                s.heading = heading
                return CfEnd("hall", [s] if s.views else [], k, metres)
            seen = tracker.update(look, self.steps)
            if seen is not None:
                seen.heading = heading
                mark, beside = _majority(seen.votes) in ignore, seen.side in ("left", "right")
                if mark and beside and metres >= MARK_PASS_M:
                    seen.fresh = True                 # the start's own picture cannot pass this far on
                elif mark or (beside and _recognised(seen.votes) in halls):
                    seen = None
            if seen is not None and sum(t == "hall" for t in types) >= 2:
                if FAR_PICTURE and seen.side in ("left", "right"):
                    seen = None                       # a hall side wall's picture, leaving the view at the mouth
                else:
                    seen.side = "hall"                # the hall's own picture, on its far wall
                    return CfEnd("hall", [seen], k, metres)
            if seen is not None:
                found = [seen]
                if seen.side in ("left", "right"):
                    for f in self._facing(look, seen.side):
                        f.heading = heading
                        found.append(f)
                    self.driven_on = self._cf_on(beh, DOOR_ON_M)
                    if HALL_SIDE_CHECK and self._hall_ahead(beh):
                        # a hall side wall's picture: on into the hall
                        self.on_event(ExploreEvent("hall side", self.activations,
                                                   place=_majority(seen.votes) or "", detail=seen.side))
                        types.extend(["hall"] * PD_WINDOW)
                        metres += self.driven_on
                        continue
                return CfEnd("door" if seen.side != "ahead" else "ahead", found, k, metres)
            vx, vy, om = beh.act(obs.gray)
            fb = self.body.act(vx, vy, om)
            recent.append(self.gyro.heading)
            metres += math.hypot(vx, vy) * CONTROL_DT
            self.steps += 1
            changed, prev = image_changed(obs.gray, prev)
            still = 0 if (changed and not fb.collided) else still + 1
            if still >= NO_PROGRESS_STEPS:
                return CfEnd("dead end", [], k, metres)
        return CfEnd("timeout", [], CF_LIMIT, metres)

    def _hall_ahead(self, beh) -> bool:
        """Whether a hall begins within HALL_PEEK_M: the cf goes on that far and pd says hall in
        HALL_PEEK_NEED of the last HALL_PEEK_FRAMES views (see HALL_SIDE_CHECK).  If not, the same
        commands run backwards in reverse order bring the robot back to where the door's io begins,
        facing as it did (a straight back-up left it turned by what the cf had steered)."""
        log: list = []
        done = self._cf_on(beh, HALL_PEEK_M, log)
        views = [gray for gray, _ in log[len(log) - HALL_PEEK_FRAMES + 1:]] + [self.body.observe().gray]
        if sum(self.pd.predict(gray) == "hall" for gray in views) >= HALL_PEEK_NEED:
            self.driven_on += done
            return True
        for _, (vx, vy, om) in reversed(log):
            self.body.act(-vx, -vy, -om)
            self.steps += 1
        return False

    def _hall_sighting(self, look: Look, tracker: Tracker) -> Sighting:
        """The hall's picture as the most picture-like region of the frame where pd said hall, with
        its track's views (the rule in use; FAR_PICTURE switches to _far_picture)."""
        s = Sighting("hall")
        if look.region is not None:
            t = tracker.track
            if t is not None and tracker.last_col is not None and abs(look.column - tracker.last_col) <= 2:
                s = Sighting("hall", list(t.views), Counter(t.votes), list(t.steps), list(t.sizes))
            s.views.append((look.rgb, look.centre))
            s.steps.append(self.steps)
            s.sizes.append(look.size)
            s.votes[look.place] += 1
        return s

    def _far_picture(self, tracker: Tracker) -> Sighting:
        """A hall mouth's own picture: the one on the far wall, nearest straight ahead (FAR_COLUMNS),
        from views on the spot at FAR_LOOK_RAD (with the track's views if that picture was tracked on
        the way in).  The most picture-like region can be a side wall's picture, which belongs to
        another mouth: of 21 hall pictures written in 4 val buildings, 13 were not the picture of
        the mouth nearest the robot (9 another mouth's, 4 written outside the hall)."""
        s = Sighting("hall")
        mid = (self.eyes.cols - 1) / 2
        t = tracker.track
        if t is not None and tracker.last_col is not None and abs(tracker.last_col - mid) <= FAR_COLUMNS:
            s = Sighting("hall", list(t.views), Counter(t.votes), list(t.steps), list(t.sizes))
        at = 0.0
        for a in FAR_LOOK_RAD:
            at += self._rotate(a - at)
            look = self.eyes.central(self.body.observe(), FAR_COLUMNS)
            if look.region is not None:
                s.views.append((look.rgb, look.centre))
                s.steps.append(self.steps)
                s.sizes.append(look.size)
                s.votes[look.place] += 1
        self._rotate(-at)
        return s

    def _cf_on(self, beh, metres: float, log: list | None = None) -> float:
        """Go on along the corridor for ``metres`` of own odometry, as the executor does after a door's
        picture passed: it hangs 0.85 m before or past its door, so the door is then 0.15-1.85 m ahead,
        where io starts (without this the door was 0.85 or 2.55 m ahead, and io failed from 2.55).
        Returns the metres driven (less at a wall); ``log`` gets (gray frame, command) of each step."""
        done = 0.0
        while done < metres:
            gray = self.body.observe().gray
            vx, vy, om = beh.act(gray)
            fb = self.body.act(vx, vy, om)
            self.steps += 1
            if log is not None:
                log.append((gray, (vx, vy, om)))
            done += math.hypot(vx, vy) * CONTROL_DT
            if fb.collided:
                break
        return done

    def _facing(self, look: Look, side: str) -> list[Sighting]:
        """A picture near the other edge of the same frame: the door facing the one just passed."""
        cols = self.eyes.cols
        far = [r for r in look.second
               if (r % cols >= cols - EDGE_COLUMNS - 1 if side == "left" else r % cols <= EDGE_COLUMNS)]
        if not far:
            return []
        desc, obj = self.memory.detector._regions(look.rgb)
        r = max(far, key=lambda k: float(obj[0, k]))
        keep = [k for k in range(obj.shape[1]) if abs(k % cols - r % cols) <= 1]      # that picture's regions
        s = Sighting(OTHER_SIDE[side], [(look.rgb, r)], Counter(), [self.steps])
        s.votes[self.eyes.identify(desc[:, keep], obj[:, keep])] += 1
        return [s]

    # ---------------------------------------------------------------- halls
    def _picture_directions(self, heading: float) -> list[float]:
        """Directions (deg, left positive, to the heading the survey started at) of the pictures in the
        current frame, the robot turned ``heading`` deg: one per run of image-region columns with a
        region over OBJ_MIN, at the run's centre."""
        import torch
        _, obj = self.memory.detector._regions(self.body.observe().rgb)
        cols = self.eyes.cols
        _, centres = picture_runs(torch.sigmoid(obj[0]).numpy(), self.eyes.rows, cols)
        return [heading + ((cols - 1) / 2 - c) * FOV_DEG / cols for c in centres]

    def _survey_hall(self) -> set[str]:
        """The ch behaviors a hall mouth allows, from the pictures on its walls (see SURVEY_RIGHT_DEG):
        a T-shaped hall lacks one exit at each mouth, and a ch tried towards a wall drives to its step
        limit and loses the robot.  Scripted turns on the spot; it ends facing the way it came in."""
        seen: dict[str, list[float]] = {}
        at = 0.0                                              # rad turned so far
        for part, headings in (("far", SURVEY_FAR_DEG), ("right", SURVEY_RIGHT_DEG), ("left", SURVEY_LEFT_DEG)):
            for h in headings:
                at += self._rotate(math.radians(h) - at)
                seen.setdefault(part, []).extend(self._picture_directions(math.degrees(at)))
        self._rotate(-at)
        exits = set()
        if any(RIGHT_WALL_DEG[0] <= d <= RIGHT_WALL_DEG[1] for d in seen["right"]):
            exits.add("chl")                                  # a right-wall picture faces a left exit
        if any(LEFT_WALL_DEG[0] <= d <= LEFT_WALL_DEG[1] for d in seen["left"]):
            exits.add("chr")
        centred = any(abs(d) < FAR_CENTRED_DEG for d in seen["far"])
        if len(exits) < 2 or not centred:                    # every hall has at least three exits
            exits.add("chs")
        return exits

    def _in_office(self) -> bool:
        """Whether the robot stands in an office: pd looking round on the spot (see CHECK_HEADINGS).
        An io that stopped facing a hall's wall "entered" an office that was not there, and every
        triplet built on that office was wrong."""
        return self._office_views() >= CHECK_OFFICE_NEED

    def _office_views(self) -> int:
        """Of CHECK_HEADINGS views round on the spot, how many pd calls office; ends at about the
        heading it had (benchmarks/office_check.py measures this)."""
        office, at = 0, 0.0
        for k in range(CHECK_HEADINGS):
            at += self._rotate(2 * math.pi * k / CHECK_HEADINGS - at)
            office += self.pd.predict(self.body.observe().gray) == "office"
        self._rotate(2 * math.pi - at)                       # on round to about the heading it had
        return office

    def _hall_pictures(self) -> set[str]:
        """The pictures of the hall mouths found so far: one passed at the side is not an office door."""
        return {a["landmark"] for _, a in self.rec.graph.nodes(data=True)
                if a.get("kind") == "hall" and a.get("landmark")}

    # ---------------------------------------------------------------- pictures -> names
    def _name_of(self, s: Sighting, fallback: str | None = None) -> str:
        """The memory place of a sighting: the known picture its votes name (``_recognised``), else the
        one its frontal views name, else ``fallback`` (FACING_KNOWN), else a new place written from its
        views.  A name the sighting's heading rules out (COMPASS) is never taken."""
        known = None if s.fresh else _recognised(s.votes)
        if known and self._compass_contradicts(known, s):
            s.fresh, known = True, None
        if known and s.side != "hall" and self._keys_disagree(known, s.views):
            known = None
        if known:
            return self._passed(known, s)
        more, at = [], []
        if s.side in ("left", "right"):            # passing views are oblique: look at it face on first
            more, at, votes = self._look_at(s.side)
            known = _recognised(votes)
            if known and not s.fresh and not self._ruled_out(known, s):
                return self._passed(known, s)
        if fallback is not None and not s.fresh:
            return self._passed(fallback, s)
        n_track = 2 if s.side in ("left", "right") else WRITE_VIEWS
        pick = sorted(range(len(s.views)), key=lambda i: (s.sizes[i] if s.sizes else 0, i))[-n_track:]
        views = [s.views[i] for i in pick]          # the track's views where the picture looked biggest
        frames = [s.steps[i] for i in pick]
        views, frames = views + more, frames + at
        keys = self._view_keys(views)
        same = self._same_keys(keys, s) if SAME_KEYS and not s.fresh else None
        if same is not None:
            self.memory.add_keys(same, keys)
            self.on_event(ExploreEvent("same keys", self.activations, place=same, frames=frames,
                                       regions=[v[1] for v in views]))
            return self._passed(same, s)
        self._names += 1
        name = f"L{self._names}"
        self.memory.add_keys(name, keys)
        self.on_event(ExploreEvent("wrote", self.activations, place=name, frames=frames,
                                   regions=[v[1] for v in views]))
        return self._passed(name, s)

    def _view_keys(self, views: list[tuple[np.ndarray, int]]) -> np.ndarray:
        """Memory keys of (rgb, region) views of one picture, each pooled around its own region."""
        rows, cols = self.eyes.rows, self.eyes.cols
        return self.memory.detector.keys(np.stack([v[0] for v in views]),
                                         boxes=np.array([region_box(v[1], rows, cols) for v in views]))

    def _keys_disagree(self, name: str, views: list[tuple[np.ndarray, int]]) -> bool:
        """Whether the views' own keys are too unlike picture ``name``'s for the votes' name to stand
        (KEYS_CHECK): a vote scores the whole frame, so a facing or neighbouring picture in view can
        win it, while a key is pooled around the tracked picture alone."""
        if not KEYS_CHECK or not views or name not in self.memory.places:
            return False
        cos = self.memory.keys_cosine(self._view_keys(views), name)
        if cos >= KEYS_KNOWN_COS:
            return False
        self.on_event(ExploreEvent("keys disagree", self.activations, place=name,
                                   detail=f"its keys' cosine to {name}'s is {cos:.3f}"))
        return True

    def _same_keys(self, keys: np.ndarray, s: Sighting) -> str | None:
        """The written picture whose keys agree with ``keys`` (SAME_KEYS), if one does and nothing
        rules it out for sighting ``s``."""
        best, best_cos = None, KEYS_SAME_COS
        for place in self.memory.places:
            cos = self.memory.keys_cosine(keys, place)
            if cos >= best_cos:
                best, best_cos = place, cos
        return None if best is None or self._ruled_out(best, s) else best

    def _ruled_out(self, name: str, s: Sighting) -> bool:
        """Whether known picture ``name`` cannot be what sighting ``s`` shows: a hall mouth's picture
        passing at the side (HALL_NAMED_DOOR_NEW), or a heading the compass rules out (COMPASS)."""
        return ((HALL_NAMED_DOOR_NEW and s.side in ("left", "right") and name in self._hall_pictures())
                or self._compass_contradicts(name, s))

    def _known_facing(self, pairs: dict[str, str], s: Sighting) -> str | None:
        """The picture already known on ``s``'s side of the door point that the passing picture (the
        first of ``pairs``) names, if exactly one (FACING_KNOWN)."""
        name, side = next(iter(pairs.items()))
        point = self.rec._doors.get((name, side))
        if not FACING_KNOWN or point is None or self.rec.resolve(point) not in self.rec.graph:
            return None
        doors = self.rec.graph.nodes[self.rec.resolve(point)].get("doors") or {}
        keys = [k for k, side_k in doors.items() if side_k == s.side and k != START]
        return keys[0] if len(keys) == 1 else None

    def _side_heading(self, name: str, side: str) -> float | None:
        """The heading picture ``name`` should pass on ``side`` at, from where it passed before."""
        if (name, side) in self.headings:
            return self.headings[(name, side)]
        other = OTHER_SIDE.get(side)
        if other is not None and (name, other) in self.headings:
            return self.headings[(name, other)] + math.pi
        return None

    def _compass_contradicts(self, name: str, s: Sighting) -> bool:
        """Whether sighting ``s`` passed heading otherwise than picture ``name`` did before (COMPASS)."""
        if not COMPASS or s.heading is None:
            return False
        want = self._side_heading(name, s.side)
        if want is None or angle_between(want, s.heading) <= COMPASS_DEG:
            return False
        self.on_event(ExploreEvent("compass", self.activations, place=name,
                                   detail=f"passed {s.side} heading {angle_between(want, s.heading):.0f} deg off"))
        return True

    def _passed(self, name: str, s: Sighting) -> str:
        """Note the heading picture ``name`` passed at (first time only) and return ``name``."""
        if s.heading is not None and self._side_heading(name, s.side) is None and s.side != "ahead":
            self.headings[(name, s.side)] = s.heading
        return name

    def _office_sides(self, point: str) -> dict[str, str]:
        """The offices that oo and io join door point ``point`` to, and on which side of it each is."""
        g, out = self.rec.graph, {}
        for u, v, b in list(g.in_edges(point, data="behavior")) + list(g.out_edges(point, data="behavior")):
            if b in ("ool", "oor", "iol", "ior"):
                out[v if u == point else u] = "left" if b.endswith("l") else "right"
        return out

    def _other_way_out(self, here: str, node: str) -> bool:
        """Whether ``node`` already follows by cf the door point of the other direction of ``here``'s
        door (see OTHER_WAY_OUT)."""
        g = self.rec.graph
        here, node = self.rec.resolve(here), self.rec.resolve(node)
        if not OTHER_WAY_OUT or node not in g or here not in g:
            return False
        mine = self._office_sides(here)
        for w, _, b in g.in_edges(node, data="behavior"):
            if b == "cf" and w != here:
                theirs = self._office_sides(w)
                if any(o in theirs and theirs[o] != side for o, side in mine.items()):
                    return True
        return False

    def _node_of(self, end: CfEnd, survey: bool = False) -> str | None:
        """The graph place an open-ended cf ended at (creating it if new); None if nothing names it.
        ``survey``: a known hall mouth is surveyed again, and one whose exits come out otherwise is
        another mouth whose picture was taken for the known one's (HALL_EXITS_CHECK)."""
        if end.kind == "door":
            pairs: dict[str, str] = {}
            for s in end.sightings:                  # the passing picture first, then the facing one
                pairs[self._name_of(s, self._known_facing(pairs, s) if pairs else None)] = s.side
            for name in pairs:
                if name in self.rec.graph and self.rec.graph.nodes[name].get("kind") == "junction":
                    return name                      # a junction picture beside the corridor
            return self.rec.door(pairs)
        if end.kind in ("hall", "ahead"):
            kind = "hall" if end.kind == "hall" else "junction"
            if not end.sightings:
                return self.rec.anonymous(kind, kind)
            name = self._name_of(end.sightings[0])
            a = self.rec.graph.nodes[name] if name in self.rec.graph else {}
            if survey and HALL_EXITS_CHECK and end.kind == "hall" and a.get("kind") == "hall" and "exits" in a:
                exits = " ".join(sorted(self._survey_hall()))
                if exits != a["exits"]:
                    s = end.sightings[0]
                    s.fresh = True
                    mine = self._name_of(s)
                    self.on_event(ExploreEvent("misnamed hall", self.activations, place=mine,
                                               detail=f"exits {exits}, not {name}'s {a['exits']}"))
                    node = self.rec.place(mine, "hall", landmark=mine)
                    self.rec.graph.nodes[node]["exits"] = exits
                    return node
            return self.rec.place(name, kind, landmark=name)
        return None

    # ---------------------------------------------------------------- one behavior
    def _surveyed(self, node: str | None) -> str | None:
        """``node``, a hall mouth that a cf from a corridor just reached the first time given its exits."""
        if node is not None and self.rec.graph.nodes[node].get("kind") == "hall" \
                and "exits" not in self.rec.graph.nodes[node]:
            exits = " ".join(sorted(self._survey_hall()))
            self.rec.graph.nodes[node]["exits"] = exits
            self.on_event(ExploreEvent("surveyed", self.activations, place=node, detail=exits))
        return node

    def _office(self, key: str) -> str:
        node = "office-" + key
        return self.rec.place(node, "office", **({} if key == START else {"landmark": key}))

    def _facing_office(self, office: str) -> str | None:
        """The office whose door faces ``office``'s (OIO): a door point holds both doors on opposite
        sides and both doors' io odometry from that point puts them within OIO_GAP_M; else None."""
        key = self._office_key(office)
        if key == START:
            return None
        for side in ("left", "right"):
            point = self.rec._doors.get((key, side))
            if point is None or self.door_at.get((key, side)) is None:
                continue
            point = self.rec.resolve(point)
            if self.rec.resolve(self.door_at[(key, side)]) != point:
                continue
            other = OTHER_SIDE[side]
            for k, s in (self.rec.graph.nodes[point].get("doors") or {}).items():
                d = self.door_at.get((k, s))
                facing = self.rec.resolve("office-" + k)
                if (k not in (key, START) and s == other and d is not None and self.rec.resolve(d) == point
                        and abs(self.door_m[(k, s)] - self.door_m[(key, side)]) < OIO_GAP_M
                        and facing in self.rec.graph):
                    return facing
        return None

    def _corridor_heading(self, office: str) -> float | None:
        """The compass heading of travel past ``office``'s door, from where its picture passed."""
        key = self._office_key(office)
        return next((h for side in ("left", "right") if (h := self._side_heading(key, side)) is not None), None)

    def _office_key(self, node: str) -> str:
        return node[len("office-"):]

    def _execute(self, here: str, behavior: str, target: str, kind: str, body: Body | None = None) -> bool:
        """One activation with the executor's stop rules (oo, io, oio, ch, cc), on a scratch graph
        (``body``: a wrapper of the explorer's body that measures it)."""
        g = self.rec.graph.copy()
        if here not in g:
            g.add_node(here, kind="office")
        if target not in g:
            g.add_node(target, kind=kind)
        if g.has_edge(here, target):
            g.remove_edge(here, target)
        g.add_edge(here, target, behavior=behavior)
        ex = Executor(body or self.body, g, self.memory, weights=self.weights, pd=self.pd, replan=False,
                      should_stop=self.should_stop, overshoot=OVERSHOOT)
        res = ex.run([(here, behavior, target)], here)
        self.steps += res.steps
        return bool(res.activations and res.activations[-1].ok)

    def _try(self, here: str, behavior: str) -> str | None:
        """Run ``behavior`` from ``here``; record and return where it ended (None: lost)."""
        self.tries[(here, behavior)] += 1
        self.activations += 1
        kind = self.rec.graph.nodes[here]["kind"]
        start_steps = self.steps
        result: str | None = None
        why = ""                                  # how a cf that recorded nothing ended
        moved, at = False, None                   # the robot went on from where the behavior ended, to ``at``
        if behavior in ("ool", "oor"):
            if self._execute(here, behavior, "?door", "point"):
                side = "left" if behavior == "ool" else "right"
                result = self.rec.add(here, behavior, self.rec.door({self._office_key(here): side}))
                if not self._start_met and self._office_key(here) == START:
                    moved, at = True, self._meet_start_picture(result, side)
        elif behavior == "oio":
            facing, track = self._facing_office(here), TrackOdometer(self.gyro, self.pd)
            if facing is not None and self._execute(here, "oio", "?office", "office", track) and self._in_office():
                heading = self._corridor_heading(here)
                along = track.along(heading) if heading is not None else None
                if along is not None and abs(along) < OIO_ALONG_M:
                    result = self.rec.add(here, "oio", facing)
                else:                             # in the facing office all the same, not lost; no oio
                    moved, at = True, facing      # between these two (either way round)
                    self.impossible |= {(here, "oio"), (facing, "oio")}
                    why = (f"{along:+.2f} m along the corridor: doors not face to face" if along is not None
                           else "no corridor heading or no corridor seen")
        elif behavior in ("iol", "ior"):
            side = "left" if behavior == "iol" else "right"
            keys = [o for o, s in self.rec.graph.nodes[here].get("doors", {}).items() if s == side] or [START]
            odo = TurnOdometer(self.body)
            if self._execute(here, behavior, "?office", "office", odo) and self._in_office():
                result = self.rec.add(here, behavior, self._office(keys[0]))
                ahead = odo.door_ahead()
                if self.came_by == "cf" and ahead is not None and len(keys) == 1 and (keys[0], side) not in self.door_m:
                    self.door_m[(keys[0], side)] = DOOR_ON_M + ahead    # stood DOOR_ON_M past
                    self.door_at[(keys[0], side)] = self.rec.resolve(here)
                    self._merge_facing()
                    self._split_facing(self.rec.resolve(here))
            else:
                self.io_failed[(here, behavior)] += 1
            if result is None and RELABEL_JUNCTIONS and self.tries[(here, behavior)] >= TRIES:
                self._not_a_door(here, keys[0], side)
        elif behavior == "cf":
            came_by = self.came_by
            back = BACK_AFTER_OO_M if came_by in ("ool", "oor") else 0.0
            self._straight(-back)
            end = self._open_cf(self._marks(here))     # metres from where it began: after an oo, backed up
                                                        # to about its door, as a cf from a stop begins
            node = self._surveyed(self._node_of(end, survey=True))
            if node is not None and came_by in ("ool", "oor") and self._other_way_out(here, node):
                moved, at = True, node
                why = f"{node} follows the other direction of this door: the {came_by} went the other way"
            elif node is not None and self.rec.resolve(node) != self.rec.resolve(here):
                result = self.rec.add(here, "cf", node)
                if came_by == "cf" and end.kind == "door":
                    self._cf_run(here, end.metres, result)
                self._skipped_door(here, self.rec.resolve(result), end.metres)
            else:
                why = f"{end.kind} after {end.steps} steps" + (" at the place it started" if node else "")
            if result is None and end.kind == "dead end":
                self.impossible.add((here, "cf"))
                self._turn_round()
        else:                                     # ch*, cc*: into a corridor start, then on to what follows
            if self._execute(here, behavior, "?start", "point"):
                anon = self.rec.anonymous("point", "start")
                start = self.rec.add(here, behavior, anon)
                self.activations += 1
                end = self._open_cf()
                node = self._surveyed(self._node_of(end, survey=True))
                result = self.rec.add(start, "cf", node) if node is not None else None
                if (result is None and CH_NEEDS_CF and start == anon and not self.rec.graph.out_degree(start)
                        and anon not in self.rec._alias.values()):
                    self.rec.graph.remove_node(start)      # nothing known follows: the ch's end is no place yet
                    why = "no place after it: not recorded"
        self._learn_start_office()
        self._drop_doorless()
        if result is not None:
            result = self.rec.resolve(result)
            self.impossible.discard((here, behavior))
        elif self.tries[(here, behavior)] >= TRIES:
            self.impossible.add((self.rec.resolve(here), behavior))
        self.on_event(ExploreEvent("activation", self.activations, behavior,
                                   (here, behavior, result or "?"), self.steps - start_steps, result is not None,
                                   detail=why))
        _ = kind
        if moved:
            return self.rec.resolve(at) if at is not None else None
        return result

    def _meet_start_picture(self, door: str, side: str) -> str | None:
        """Learn the start office's picture right after leaving it the first time: on a little, turn
        round, and follow the corridor back until a picture passes on the door's side; that picture
        (written now, the memory being empty) names the start office and its door point ``door``.
        Without it the start office's picture is met later as a stranger's, and a picture of the
        same colours already written takes its name (500002).  Returns the place the robot is at
        after it (the door point travelling the other way; None: lost), reached by cf."""
        self._start_met = True
        self.moved_by = "cf"
        self._cf_on(self._behavior("cf"), START_ON_M)
        self._turn_round()
        back = OTHER_SIDE[side]
        end = self._open_cf()
        self.activations += 1
        if end.kind == "door" and end.sightings[0].side != back and end.steps < START_CF_STEPS:
            end = self._open_cf()                 # the facing door's picture passed first: on to ours
            self.activations += 1
        mine = end.kind == "door" and end.sightings[0].side == back and end.steps < START_CF_STEPS
        node = self._node_of(end)
        if mine:
            doors = self.rec.graph.nodes[node].get("doors", {})
            key = next((k for k, s in doors.items() if s == back), None)
            if key is not None:
                self.rec.door_pair(door, key, side)
                self._learn_start_office()
        self.on_event(ExploreEvent("start picture", self.activations, place=node, ok=mine, detail=end.kind))
        return node

    def _marks(self, node: str) -> set[str]:
        """The pictures that mark ``node`` (a cf from there ignores them): with a door point's, those
        of the point it shares a stop with (``same_stop``), whose picture may pass after its own."""
        g = self.rec.graph
        a = g.nodes[node]
        if a.get("kind") != "point":
            return {a.get("landmark") or node}
        out = set(a.get("doors") or {})
        for u, _, d in g.in_edges(node, data=True):
            if d.get("same_stop"):
                out |= set(g.nodes[u].get("doors") or {})
        return out

    def _not_a_door(self, node: str, key: str, side: str) -> None:
        """Entering at picture ``key`` failed twice: it marks a junction arrival, not an office door."""
        g = self.rec.graph
        doors = g.nodes[node].get("doors", {})
        if list(doors) == [key]:
            g.nodes[node]["kind"] = "junction"
            g.nodes[node]["landmark"] = key
            g.nodes[node].pop("doors")
            self.rec._doors.pop((key, side), None)
            nx.relabel_nodes(g, {node: key}, copy=False)
            self.rec._alias[node] = key

    def _learn_start_office(self) -> None:
        """One door point has one office on each side.  Two picture names on one side of a door point
        (the start office's and a picture's, or one picture written twice) name one office, unless
        their keys say two pictures (SIDE_KEYS)."""
        g = self.rec.graph
        for node in list(g.nodes):
            if node not in g:
                continue
            doors = g.nodes[node].get("doors") or {}
            for side in ("left", "right"):
                keys = [k for k, s in doors.items() if s == side]
                if len(keys) < 2:
                    continue
                keys.sort(key=lambda k: (k == START, k))
                keep = self._office(keys[0])
                for other in keys[1:]:
                    if SIDE_KEYS and other != START and not self._one_picture(keys[0], other, node, side):
                        continue
                    if "office-" + other in g and other == START:
                        self.rec.merge(keep, "office-" + other)
                    elif "office-" + other in g:
                        self.rec.merge(keep, "office-" + other)
                    if other == START:
                        doors.pop(START)
                        self.rec._doors.pop((START, side), None)

    def _one_picture(self, a: str, b: str, node: str, side: str) -> bool:
        """Whether names ``a`` and ``b``, both on ``side`` of door point ``node``, are one picture by
        their keys (SIDE_KEYS); the first time they are not, an event says so."""
        if a not in self.memory.places or b not in self.memory.places:
            return True
        cos = keys_agreement(self.memory, a, b)
        if cos >= MIN_COS:
            return True
        if (a, b) not in self.kept_apart:
            self.kept_apart.add((a, b))
            self.on_event(ExploreEvent("kept apart", self.activations, place=node,
                                       detail=f"{a} and {b} on the {side}: keys' cosine {cos:.3f}"))
        return False

    # ---------------------------------------------------------------- where to next
    def _options(self, node: str) -> list[str]:
        a = self.rec.graph.nodes[node]
        kind = a.get("kind")
        if kind == "office":
            return ["oor", "ool"] + (["oio"] if OIO and self._facing_office(node) is not None else [])
        if kind == "hall":
            return [b for b in ("chs", "chl", "chr") if b in a.get("exits", "chs chl chr").split()]
        if kind == "junction":
            return ["ccc", "ccl", "ccr"]
        sides = set((a.get("doors") or {}).values())
        return (["iol"] if "left" in sides else []) + (["ior"] if "right" in sides else []) + ["cf"]

    def _todo(self) -> list[tuple[str, str]]:
        g = self.rec.graph
        out = []
        for node in g.nodes:
            done = {b for _, _, b in g.out_edges(node, data="behavior")}
            for b in self._options(node):
                if b not in done and (node, b) not in self.impossible and self.tries[(node, b)] < TRIES:
                    out.append((node, b))
        return out

    def _cf_predecessor(self, node: str) -> str | None:
        return next((u for u, _, b in self.rec.graph.in_edges(node, data="behavior") if b == "cf"), None)

    def _next(self, here: str, arrived_by: str | None) -> tuple[list, tuple[str, str]] | None:
        """The nearest untried (place, behavior) and the plan to get there (fewest activations).  An
        office is entered only from a door point reached by ``cf``: leaving an office ends past its door."""
        from agent.planner import activations, plan_route
        best = None
        for node, b in self._todo():
            io = b in ("iol", "ior")
            if node == here and (not io or arrived_by == "cf"):
                return [], (node, b)
            via = self._cf_predecessor(node) if io else node
            if via is None or not nx.has_path(self.rec.graph, here, via):
                continue
            plan = plan_route(self.rec.graph, here, via) if via != here else []
            if io:
                plan = plan + [(via, "cf", node)]
            key = (activations(plan), len(plan))
            if best is None or key < best[0]:
                best = (key, plan, (node, b))
        return None if best is None else (best[1], best[2])

    def _wander(self, here: str, arrived_by: str | None) -> tuple[str | None, str | None]:
        """One step of a walk: a behavior picked at random among those ``here`` allows (tried before or
        not, but not ruled out), run and recorded as any other.  The walk must move: before, a robot in
        a hall that only recognised the hall's picture "relocalised" there without moving, again and
        again until the walks were used up.  Offices are entered only from a door reached by cf."""
        options = [b for b in self._options(here) if (here, b) not in self.impossible
                   and (b not in ("iol", "ior") or arrived_by == "cf")]
        if not options:
            return None, None
        behavior = options[int(self.rng.integers(len(options)))]
        got = self._try(here, behavior)
        return got, self._arrival(behavior)

    def _arrival(self, behavior: str) -> str:
        """The behavior that brought the robot where the last ``_try`` of ``behavior`` left it (cf after
        the start-picture look), read once."""
        by, self.moved_by = self.moved_by or behavior, None
        return by

    def _navigate(self, here: str, plan: list) -> str | None:
        if PICTURE_PAST and PICTURE_PAST_LIVE:
            self._mark_picture_past()
        ex = Executor(self.body, self.rec.graph, self.memory, weights=self.weights, pd=self.pd,
                      should_stop=self.should_stop, overshoot=OVERSHOOT)
        res = ex.run(plan, here)
        self.steps += res.steps
        self.activations += len(res.activations)
        self.on_event(ExploreEvent("navigate", self.activations, steps=res.steps, ok=res.success,
                                   place=res.believed_place, detail=res.failure or ""))
        if res.success:
            for u, b, v in res.executed:
                self.confirmed[(self.rec.resolve(u), b, self.rec.resolve(v))] += 1
        elif DOUBT_EDGES:
            failed = [a for a in res.activations if not a.ok]
            if failed and not res.interrupted:
                self._doubt(failed[-1].triplets)
        return plan[-1][2] if res.success else None

    def _doubt(self, triplets: list) -> None:
        """A plan failed in the activation that ran ``triplets``: each is doubted once more, and one
        doubted more often than plans over it succeeded is dropped, its (place, behavior) untried again
        (at most REDO_TRIES times), so that exploring it afresh records where it really leads."""
        g = self.rec.graph
        for u, b, v in triplets:
            key = (self.rec.resolve(u), b, self.rec.resolve(v))
            if not g.has_edge(key[0], key[2]) or g.edges[key[0], key[2]]["behavior"] != b:
                continue
            self.doubts[key] += 1
            if self.doubts[key] > self.confirmed[key] and self.redone[(key[0], b)] < REDO_TRIES:
                g.remove_edge(key[0], key[2])
                self.redone[(key[0], b)] += 1
                self.tries[(key[0], b)] = 0
                self.impossible.discard((key[0], b))
                self.on_event(ExploreEvent("dropped", self.activations, b, key))

    def _relocalise(self) -> str | None:
        """Lost: follow the corridor (turning round at dead ends) until a picture says where we are."""
        attempt, left = 0, 0
        while attempt < 4:
            if self._spent():
                return None
            if self.pd.predict(self.body.observe().gray) == "office":     # in a room: out first
                self._execute("?office", "oor", "?door", "point")
            end = self._open_cf(lost=True)
            self.activations += 1
            if LEAVE_HALL and end.kind == "hall" and end.steps < INSIDE_HALL_STEPS and left < LEAVE_HALL_TRIES:
                left += 1                            # not an attempt: the next one starts in a corridor
                ok = self._leave_hall()
                self.on_event(ExploreEvent("left hall", self.activations, ok=ok))
                continue
            attempt += 1
            if end.kind in ("door", "ahead") or (end.kind == "hall" and end.sightings):
                node = self._node_of(end)
                self.on_event(ExploreEvent("relocalised", self.activations, place=node, detail=end.kind))
                return self.rec.resolve(node)
            if end.kind == "hall":
                self._rotate(math.pi / 2)            # inside a hall, no picture in view: look elsewhere
                self._straight(1.0)
            else:
                self._turn_round()
        return None

    def _leave_hall(self) -> bool:
        """Lost inside a hall: drive the cf net until pd says corridor steadily while the robot makes
        progress and then goes on LEAVE_HALL_ON_M without hitting a wall (near a wall or a corner pd
        says corridor too), turning round where it stalls (see LEAVE_HALL).  False: still in the hall."""
        beh = self._behavior("cf")
        still, prev, run = 0, None, 0
        for _ in range(LEAVE_HALL_STEPS):
            obs = self.body.observe()
            corridor = self.pd.predict(obs.gray) == "corridor"
            vx, vy, om = beh.act(obs.gray)
            fb = self.body.act(vx, vy, om)
            self.steps += 1
            changed, prev = image_changed(obs.gray, prev)
            moving = changed and not fb.collided
            run = run + 1 if corridor and moving else 0
            if run >= LEAVE_HALL_RUN and self._cf_on(beh, LEAVE_HALL_ON_M) >= LEAVE_HALL_ON_M - 0.05:
                return True                      # on into the corridor without hitting a wall
            still = 0 if moving else still + 1
            if still >= NO_PROGRESS_STEPS or run >= LEAVE_HALL_RUN:
                self._turn_round()
                beh, still, prev, run = self._behavior("cf"), 0, None, 0
        return False

    def _one_door(self, node: str) -> tuple[str, str] | None:
        """The (office key, side) of door point ``node`` when it has exactly one door, else None."""
        node = self.rec.resolve(node)
        doors = (self.rec.graph.nodes[node].get("doors") or {}) if node in self.rec.graph else {}
        return next(iter(doors.items())) if len(doors) == 1 else None

    def _cf_run(self, start: str, metres: float, end: str) -> None:
        """Note an open cf from door point ``start`` (where the cf before it stopped) that drove
        ``metres`` until the picture of door point ``end`` left the view: the two may be one place,
        with facing doors or (on one side) one door whose picture was written twice (``_merge_facing``)."""
        a, b = self._one_door(start), self._one_door(end)
        if a is not None and b is not None and START not in (a[0], b[0]):
            self.cf_runs.append((a, metres, b))
            self._merge_facing()

    def door_gap(self, a: tuple[str, str], metres: float, b: tuple[str, str]) -> float:
        """Metres from door ``a`` to door ``b`` by odometry, for a cf run noted by ``_cf_run``."""
        return DOOR_ON_M + metres + self.door_m[b] - self.door_m[a]

    def _merge_facing(self) -> None:
        """Merge the door points of each noted cf run whose doors odometry puts within MERGE_DISTANCE
        of each other (see MERGE_FACING); two names on one side then make one office.  The run
        started DOOR_ON_M past where the first door's picture left the view; the second door is
        ``door_m`` past where its picture did."""
        if not MERGE_FACING:
            return
        g = self.rec.graph
        for a, metres, b in list(self.cf_runs):
            if a not in self.door_m or b not in self.door_m:
                continue
            p, q = self.rec.resolve(self.rec._doors[a]), self.rec.resolve(self.rec._doors[b])
            gap = self.door_gap(a, metres, b)
            self.cf_runs.remove((a, metres, b))
            if p == q or not (g.has_edge(p, q) and g.edges[p, q]["behavior"] == "cf"):
                continue
            if self._one_door(p) != a or self._one_door(q) != b or g.edges[p, q].get("same_stop"):
                continue
            if abs(gap) < MERGE_DISTANCE:
                kept = self.rec.merge(p, q)
                self.merged.append((kept, q))
                self._learn_start_office()            # one side's two names: one office, written twice
                self.on_event(ExploreEvent("merged", self.activations, "cf", (p, "cf", q),
                                           detail=f"doors {gap:+.2f} m apart by odometry"))
            elif gap <= -MERGE_DISTANCE and SPLIT_FACING:
                self.rec.reorder(p, q)                # q's door comes first: its picture passed second
                self.split.append((q, p))
                self.on_event(ExploreEvent("reordered", self.activations, "cf", (q, "cf", p),
                                           detail=f"doors {gap:+.2f} m apart by odometry"))

    def _cf_metres(self, u: str, v: str) -> float | None:
        """Own odometry of the last open cf recorded from ``u`` to ``v`` (names as they are now); None for
        a cf made by ``_skipped_door`` (a difference of two runs: on eval 1000010 a second insertion
        built on one put a door point into the wrong corridor)."""
        u, v = self.rec.resolve(u), self.rec.resolve(v)
        return next((m for a, b, m in reversed(self.cf_m)
                     if self.rec.resolve(a) == u and self.rec.resolve(b) == v), None)

    def _stop_first(self, node: str) -> str:
        """The first of the door points that share a stop with ``node`` (``same_stop`` cf into it)."""
        g, seen = self.rec.graph, {node}
        while True:
            u = next((u for u, _, d in g.in_edges(node, data=True) if d.get("same_stop")), None)
            if u is None or u in seen:
                return node
            node = u
            seen.add(u)

    def _skipped_door(self, here: str, end: str, metres: float) -> None:
        """A cf from ``here`` just ended at ``end`` after ``metres``: if another point's cf ends there
        too, SKIPPED_DOOR_M or more longer or shorter, the longer one passed the other's start without
        seeing its picture; it now ends at that start (see SKIPPED_DOOR)."""
        here = self.rec.resolve(here)
        self.cf_m.append((here, end, metres))
        if not SKIPPED_DOOR or end not in self.rec.graph:
            return
        g = self.rec.graph
        if not g.has_edge(here, end):
            return                                # the recorder kept an earlier end (a conflict)
        for other, _, d in list(g.in_edges(end, data=True)):
            if other == here or d["behavior"] != "cf" or d.get("same_stop"):
                continue
            theirs = self._cf_metres(other, end)
            if theirs is None or abs(theirs - metres) < SKIPPED_DOOR_M:
                continue
            far, near = (here, other) if metres > theirs else (other, here)
            near = self._stop_first(near)
            if near == far or g.nodes[near].get("kind") != "point" or not g.nodes[near].get("doors") \
                    or g.nodes[far].get("kind") != "point":
                continue                          # the skipped start is a door point; the far one a point
            if self.rec._cf_from_others(near, far) \
                    or any(b == "cf" and v != end for _, v, b in g.out_edges(far, data="behavior")):
                continue
            g.remove_edge(far, end)
            if not g.has_edge(far, near):
                self.rec.add(far, "cf", near)
            self.inserted.append((far, near, end))
            self.on_event(ExploreEvent("skipped door", self.activations, "cf", (far, "cf", near),
                                       place=end, detail=f"cf to {end} {max(metres, theirs):.1f} m from "
                                       f"{far}, {min(metres, theirs):.1f} m from {near}"))
            return

    def _split_facing(self, node: str) -> None:
        """Split door point ``node`` into two in door order when its two doors (one on each side, both
        measured from this point) are SPLIT_M or more apart by odometry (see SPLIT_FACING)."""
        if not SPLIT_FACING or node not in self.rec.graph:
            return
        doors = self.rec.graph.nodes[node].get("doors") or {}
        if len(doors) != 2 or set(doors.values()) != {"left", "right"} or START in doors:
            return
        x, y = doors.items()
        if any(self.door_at.get(d) != node for d in (x, y)):
            return
        gap = self.door_m[y] - self.door_m[x]
        if abs(gap) < SPLIT_M:
            return
        first, second = (x, y) if gap > 0 else (y, x)
        pair = self.rec.split(node, dict([first]), dict([second]))
        self.split.append(pair)
        self.on_event(ExploreEvent("split", self.activations, "cf", (pair[0], "cf", pair[1]),
                                   detail=f"doors {abs(gap):.2f} m apart by odometry"))

    def _doorless(self) -> list[str]:
        """Door points that only cf led to and from, from which every io was tried and none entered an
        office (io failures counted under the names the points have now)."""
        g, failed = self.rec.graph, Counter()
        for (node, b), n in self.io_failed.items():
            failed[(self.rec.resolve(node), b)] += n
        out = []
        for node, a in g.nodes(data=True):
            if a.get("kind") != "point" or not a.get("doors"):
                continue
            if not all(failed[(node, "iol" if side == "left" else "ior")] for side in a["doors"].values()):
                continue
            if all(b == "cf" for _, _, b in list(g.in_edges(node, data="behavior")) + list(g.out_edges(node, data="behavior"))):
                out.append(node)                  # else entered from, or reached by leaving an office: a door
        return out

    def _drop_doorless(self) -> None:
        """Drop each doorless point (``_doorless``) marked only by a picture now known as a hall mouth's
        (DROP_HALL_DOORS), or a dead end with no cf out left to try (DROP_DEAD_ENDS), and let its cf
        predecessor try its cf again: that cf ignores the picture at the side now and goes on.  The
        robot's belief that it is at such a point becomes the predecessor."""
        g, halls = self.rec.graph, self._hall_pictures()
        for node in self._doorless():
            doors = g.nodes[node]["doors"]
            preds = [u for u, _, b in g.in_edges(node, data="behavior") if b == "cf"]
            if len(doors) != 1 or len(preds) != 1 or self.redone[(preds[0], "cf")] >= REDO_TRIES:
                continue
            hall = DROP_HALL_DOORS and next(iter(doors)) in halls
            dead = DROP_DEAD_ENDS and not any(b == "cf" for _, _, b in g.out_edges(node, data="behavior")) \
                and ((node, "cf") in self.impossible or self.tries[(node, "cf")] >= TRIES)
            if not (hall or dead):
                continue
            if dead and not hall:
                self.not_doors |= set(doors)
            self.rec.drop(node, preds[0])
            self.redone[(preds[0], "cf")] += 1
            self.tries[(preds[0], "cf")] = 0
            self.impossible.discard((preds[0], "cf"))
            self.on_event(ExploreEvent("dropped door" if hall else "dropped dead end", self.activations,
                                       place=node, detail=preds[0]))

    def _cut_doorless(self) -> list[str]:
        """Cut out the doorless points (``_doorless``: see CUT_DOORLESS); each cf into one and each cf
        out of it become one cf.  Returns their names."""
        g, cut = self.rec.graph, []
        for node in self._doorless():
            before = [u for u, _, b in g.in_edges(node, data="behavior") if b == "cf"]
            after = [v for _, v, b in g.out_edges(node, data="behavior") if b == "cf"]
            g.remove_node(node)
            cut.append(node)
            for u in before:
                for v in after:
                    if u != v and not g.has_edge(u, v):
                        g.add_edge(u, v, behavior="cf")
            self.on_event(ExploreEvent("cut", self.activations, place=node))
        return cut

    # ---------------------------------------------------------------- the whole exploration
    def run(self) -> ExploreResult:
        here = self._office(START)
        arrived_by: str | None = None
        stopped, wanders = "done", 0
        while True:
            spent = self._spent()
            if spent:
                stopped = spent
                break
            self._drop_doorless()                 # plans that failed count as tries too
            here = self.rec.resolve(here)
            nxt = self._next(here, arrived_by)
            if nxt is None:
                if not self._todo():
                    break
                wanders += 1                          # untried behaviors that the graph so far cannot reach:
                if wanders > MAX_WANDERS:             # walk the corridors to find a way to them
                    stopped = "unreachable"
                    break
                at, arrived_by = self._wander(here, arrived_by)
                self.came_by = arrived_by
                why = "no known way to the untried behaviors"
            else:
                plan, (node, behavior) = nxt
                at = self._navigate(here, plan) if plan else here
                if plan and at is not None:
                    self.came_by = plan[-1][1]
                if at is None:
                    self.tries[(node, behavior)] += 1  # a place it cannot get to counts as a try
                    why = f"on the way to {node}"
                else:
                    at, why = self._try(self.rec.resolve(node), behavior), f"after {behavior}"
                    arrived_by = self.came_by = self._arrival(behavior)
            if at is None:
                self.on_event(ExploreEvent("lost", self.activations, detail=why))
                at, arrived_by = self._relocalise(), "cf"
                self.came_by = arrived_by
                if at is None:
                    stopped = "lost"
                    break
            here = at
        uncut = self.rec.graph.copy()
        cut = self._cut_doorless() if CUT_DOORLESS else []
        todo = self._todo()
        untried = [f"{n} {b}" for n, b in todo]
        failed = sorted(f"{n} {b}" for n, b in self.impossible if n not in cut)
        uncompleted = self.rec.graph.copy()
        completed = self._complete(todo) if CORRIDOR_ORDER else []
        if PICTURE_PAST:
            self._mark_picture_past()
        unmerged, twice = self.rec.graph, twice_written(self.rec.graph, self.memory) if PICTURE_MERGE else []
        graph = merge_pictures(unmerged, self.memory, twice) if twice else unmerged
        for keep, drop, cos in twice:
            self.on_event(ExploreEvent("picture merged", self.activations, place=drop,
                                       detail=f"{keep}: one picture written twice (keys' cosine {cos:.3f})"))
        start = self.rec.resolve(f"office-{START}")          # kept: where the robot began
        lone = [n for n, a in graph.nodes(data=True)
                if a.get("kind") == "office" and not graph.degree(n) and n != start] if DROP_EDGELESS_OFFICES else []
        if lone:
            graph = graph.copy()
            graph.remove_nodes_from(lone)
            for node in lone:
                self.on_event(ExploreEvent("dropped office", self.activations, place=node))
        same = same_pictures(graph, self.memory) if SAME_PICTURE else []
        if same:
            graph = graph.copy() if graph is unmerged else graph
            graph.graph["same_picture"] = [[a, b] for a, b, _ in same]
            for a, b, cos in same:
                self.on_event(ExploreEvent("same picture", self.activations, place=a,
                                           detail=f"{b} (keys' cosine {cos:.3f})"))
        if INFER_OFFICES:
            known = {p for pair in graph.graph.get("same_picture", ()) for p in pair}
            graph = graph.copy() if graph is unmerged else graph
            for u, b, v in infer_offices(graph, known):
                completed.append(f"{b} {u} -> {v} inferred: its picture passed there both ways")
                self.on_event(ExploreEvent("completed", self.activations, detail=completed[-1]))
        return ExploreResult(graph, self.memory, self.activations, self.steps, untried, failed,
                             list(self.rec.conflicts), stopped, cut, uncut, list(self.merged), list(self.split),
                             [(self.rec.resolve(u), self.rec.resolve(v)) for u, v, _ in self.inserted],
                             completed, uncompleted, twice, unmerged)

    def _mark_picture_past(self) -> None:
        """Each door point's ``picture_past``: for each office picture on it, whether it hangs past its
        door in that point's direction of travel, from the io odometry of this direction or of the
        other (see PICTURE_PAST)."""
        for node, attrs in self.rec.graph.nodes(data=True):
            past = {}
            for picture, side in (attrs.get("doors") or {}).items():
                if (picture, side) in self.door_m:
                    this = picture_past(self.door_m[(picture, side)])
                elif (picture, OTHER_SIDE.get(side)) in self.door_m:
                    other = picture_past(self.door_m[(picture, OTHER_SIDE[side])])
                    this = None if other is None else not other
                else:
                    this = None
                if this is not None:
                    past[picture] = this
            if past:
                attrs["picture_past"] = past
            else:
                attrs.pop("picture_past", None)

    def _complete(self, untried: list[tuple[str, str]]) -> list[str]:
        """The finished graph completed from each corridor's one order of doors (see CORRIDOR_ORDER);
        returns what changed, one line each (also sent as events)."""
        g, out = self.rec.graph, []
        for u, v, chain in repair_skips(g):
            out.append(f"cf {u} -> {v} skipped doors: now {' -> '.join(chain)}")
        out += [f"cf {u} -> {v} inferred from the other direction" for u, v in fill_reverse(g)]
        if INFER_UNTRIED_IO:
            out += [f"{b} {p} -> {o} inferred: never tried" for p, b, o in infer_untried_io(g, untried)]
        if INFER_KNOWN_IO:
            out += [f"{b} {p} -> {o} inferred: its picture passed there" for p, b, o in infer_known_io(g)]
        if REACH_ISLANDS:
            out += [f"cf {u} -> {v} inferred from the other direction: nothing else reaches {v}"
                    for u, v in reach_islands(g, self.rec.resolve(f"office-{START}"))]
        for line in out:
            self.on_event(ExploreEvent("completed", self.activations, detail=line))
        return out

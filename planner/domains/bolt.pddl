;; Bolt disassembly with a nutrunner: the five primitives of the NeuroSymbolic TAMP paper
;; (Approach, Mate, Push, Insert, Disassemble), written as valid typed PDDL.
;;
;; target_aim and target_clear are neural predicates: their values come from the wrist
;; camera's classifiers (softmax [p_true, p_false]), not from Approach. The paper's listing
;; lets Approach add them, but then Mate and Push (which need them false) could never apply;
;; here Approach only brings the tool above the bolt and starts observing, and the perceived
;; values are part of the initial state (or of the beliefs handed to the planner).
(define (domain bolt-disassembly)
  (:requirements :strips :typing :negative-preconditions)
  (:types bolt sensor - object)
  (:predicates
    (have_coarse_pose ?b - bolt)        ; a coarse bolt position is known (global camera)
    (above_bolt ?b - bolt)              ; the nutrunner hovers above the bolt
    (observing ?s - sensor ?b - bolt)   ; the wrist sensor sees the bolt
    (target_aim ?b - bolt)              ; neural: socket centreline aligned with the bolt
    (target_clear ?b - bolt)            ; neural: no obstacle around the bolt
    (view_blocked ?b - bolt)            ; a Mate could not see the head (the executive's record)
    (cramped ?b - bolt)                 ; socket seated on the bolt head (engaged)
    (disassembled ?b - bolt))

  ;; Move the nutrunner above the bolt using its coarse pose; no contact.
  (:action approach
    :parameters (?b - bolt ?s - sensor)
    :precondition (and (have_coarse_pose ?b) (not (above_bolt ?b)))
    :effect (and (above_bolt ?b) (observing ?s ?b)))

  ;; Align the socket's centreline with the bolt's using the wrist sensor. It needs to see
  ;; the head: after a Mate that could not, something must be pushed out of the view first.
  (:action mate
    :parameters (?b - bolt ?s - sensor)
    :precondition (and (above_bolt ?b) (observing ?s ?b) (not (target_aim ?b))
                       (not (view_blocked ?b)))
    :effect (target_aim ?b))

  ;; Push obstacles away from the bolt (and out of the wrist camera's view of the head).
  (:action push
    :parameters (?b - bolt ?s - sensor)
    :precondition (and (above_bolt ?b) (observing ?s ?b) (not (target_clear ?b)))
    :effect (and (target_clear ?b) (not (view_blocked ?b))))

  ;; Lower and rotate the socket until it seats (stop above 5 Nm).
  (:action insert
    :parameters (?b - bolt)
    :precondition (and (above_bolt ?b) (target_aim ?b) (target_clear ?b))
    :effect (cramped ?b))

  ;; Unscrew: rotate counter-clockwise while retracting at one pitch per turn.
  (:action disassemble
    :parameters (?b - bolt)
    :precondition (cramped ?b)
    :effect (and (disassembled ?b) (not (cramped ?b)) (not (above_bolt ?b)))))

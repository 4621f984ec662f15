; Delivery with object fluents and derived predicates: trucks drive between places on a
; road network; a package is at a place or in a truck (an object-valued fluent of type
; (either place truck)); unloading puts it where the truck is (a value copied from
; another fluent). Derived: CONNECTED (the transitive closure of ROAD: static, folded away
; by the grounder), FULL (a truck carries two packages), DELIVERED (a package is at its
; destination). The hub is a constant.
(define (domain delivery)
  (:requirements :typing :object-fluents :derived-predicates :negative-preconditions
                 :disjunctive-preconditions :quantified-preconditions :equality)
  (:types place truck package)
  (:constants hub - place)
  (:predicates
    (road ?from - place ?to - place)
    (connected ?from - place ?to - place)
    (destination ?p - package ?l - place)
    (full ?t - truck)
    (delivered ?p - package))
  (:functions
    (truck-at ?t - truck) - place
    (package-at ?p - package) - (either place truck))
  (:derived (connected ?from - place ?to - place)
    (or (road ?from ?to)
        (exists (?via - place) (and (road ?from ?via) (connected ?via ?to)))))
  (:derived (full ?t - truck)
    (exists (?p ?q - package)
      (and (not (= ?p ?q)) (= (package-at ?p) ?t) (= (package-at ?q) ?t))))
  (:derived (delivered ?p - package)
    (exists (?l - place) (and (destination ?p ?l) (= (package-at ?p) ?l))))
  (:action drive
    :parameters (?t - truck ?from - place ?to - place)
    :precondition (and (= (truck-at ?t) ?from) (road ?from ?to) (connected ?to hub))
    :effect (assign (truck-at ?t) ?to))
  (:action load
    :parameters (?p - package ?t - truck ?l - place)
    :precondition (and (= (package-at ?p) ?l) (= (truck-at ?t) ?l) (not (full ?t))
                       (not (delivered ?p)))
    :effect (assign (package-at ?p) ?t))
  (:action unload
    :parameters (?p - package ?t - truck)
    :precondition (and (= (package-at ?p) ?t)
                       (or (exists (?l - place) (and (= (truck-at ?t) ?l) (destination ?p ?l)))
                           (= (truck-at ?t) hub)))
    :effect (assign (package-at ?p) (truck-at ?t))))

; Two trucks, three packages on a ring road with a spur.
(define (problem delivery-small)
  (:domain delivery)
  (:objects north east south west depot - place  t1 t2 - truck  p1 p2 p3 - package)
  (:init
    (road hub north) (road north hub) (road north east) (road east north)
    (road east south) (road south east) (road south west) (road west south)
    (road west hub) (road hub west) (road south depot) (road depot south)
    (= (truck-at t1) hub) (= (truck-at t2) south)
    (= (package-at p1) north) (= (package-at p2) depot) (= (package-at p3) east)
    (destination p1 south) (destination p2 west) (destination p3 hub))
  (:goal (forall (?p - package) (delivered ?p))))

; Two cities, one package to carry across by truck, plane and truck.
(define (problem logistics-two-cities)
  (:domain logistics)
  (:objects c1 c2 - city  l1 - location  a1 a2 - airport  t1 t2 - truck  plane - airplane
            p1 - package)
  (:init (in-city l1 c1) (in-city a1 c1) (in-city a2 c2)
         (at t1 l1) (at t2 a2) (at plane a1) (at p1 l1))
  (:goal (at p1 a2)))

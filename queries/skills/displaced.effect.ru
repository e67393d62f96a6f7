# ?target, held by ?arm, was pushed out of its place on ?other by what another arm put onto it
# (the BDU's idler shaft out of its bearing, by its end cap): it is no longer in place nor
# attached to ?other, so that ?arm may put it in again. What is attached to it stays so: it
# moved with it.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?target fa:isPlaced true . ?target fa:attachedTo ?other } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?arm fa:holds ?target }
}

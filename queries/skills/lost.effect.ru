# ?target did not stay where ?arm let go of it (nothing secured it yet, and it fell or slid
# away, or dropped out of the part put onto it): it is no longer in place, attached, secured or
# loosened, and nothing is attached to it any more. The dispatcher leaves it out.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?target ?p ?o } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world {
    ?target ?p ?o .
    VALUES ?p { fa:isPlaced fa:attachedTo fa:isSecured fa:isLoosened }
  }
} ;
DELETE { GRAPH ?world { ?part fa:attachedTo ?target } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?part fa:attachedTo ?target }
}

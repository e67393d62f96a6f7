# Taking ?target off and putting it on the table: ?arm lets go, and the part is no longer in
# place, attached, secured or loosened; nor are the parts delivered in it, which go with it.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?arm fa:holds ?target . ?target ?p ?o } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world {
    ?arm fa:holds ?target .
    OPTIONAL {
      ?target ?p ?o .
      VALUES ?p { fa:isPlaced fa:attachedTo fa:isSecured fa:isLoosened }
    }
  }
} ;
DELETE { GRAPH ?world { ?part fa:isPlaced true } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?part fa:attachedTo ?target ; fa:isPlaced true }
}

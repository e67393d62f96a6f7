# ?target did not stay where ?arm let go of it (nothing secured it yet, and it fell or slid
# away): it is no longer in place, attached, secured or loosened. The dispatcher leaves it out.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?target ?p ?o } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world {
    ?target ?p ?o .
    VALUES ?p { fa:isPlaced fa:attachedTo fa:isSecured fa:isLoosened }
  }
}

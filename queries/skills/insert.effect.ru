# Inserting attaches ?target to ?other; ?target is placed only if ?other is. A part put on a
# subassembly held in the air (the perfume's spring on its straw) is placed with it later, by
# rules/placed.rq, when the subassembly goes in.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?target fa:attachedTo ?other } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
} ;
INSERT { GRAPH ?world { ?target fa:isPlaced true } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?other fa:isPlaced true }
}
